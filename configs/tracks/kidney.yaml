# Kidney: this project's (agileflight's) own design of the Kidney shape that the paper names
# among its nine human-designed test tracks. The paper does not publish that layout; this is not it.
# Shape: a bean-shaped loop: sweeping turns around a concave south side, climbing to the north-east.
# Arena as SplitS (24 x 17 x 6 m); gates 1.5 m; yaw_deg is the pass direction (degrees).
name: kidney
source: 'agileflight design: Kidney'
gate_size: 1.5
bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]
start: {position: [-7.15, -0.95, 1.55], yaw_deg: 86.0}
gates:
  - {position: [-7.0, 1.05, 1.55], yaw_deg: 86.0}
  - {position: [-2.5, 6.15, 2.4], yaw_deg: 13.0}
  - {position: [4.85, 6.35, 3.3], yaw_deg: -6.0}
  - {position: [10.95, 2.75, 3.3], yaw_deg: -64.0}
  - {position: [9.8, -4.1, 2.35], yaw_deg: -134.0}
  - {position: [3.3, -2.55, 1.5], yaw_deg: 167.0}
  - {position: [-3.5, -4.95, 1.5], yaw_deg: 167.0}
