# BigS: this project's (agileflight's) own design of the BigS shape that the paper names
# among its nine human-designed test tracks. The paper does not publish that layout; this is not it.
# Shape: a big S laid flat (three straights joined by two hairpins), closed by a high diagonal return over the middle straight.
# Arena as SplitS (24 x 17 x 6 m); gates 1.5 m; yaw_deg is the pass direction (degrees).
name: bigs
source: 'agileflight design: BigS'
gate_size: 1.5
bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]
start: {position: [-7.0, -5.0, 1.4], yaw_deg: 0.0}
gates:
  - {position: [-5.0, -5.0, 1.4], yaw_deg: 0.0}
  - {position: [5.4, -5.15, 1.45], yaw_deg: 3.0}
  - {position: [8.2, 0.4, 2.05], yaw_deg: 166.0}
  - {position: [-2.2, 0.25, 2.0], yaw_deg: -175.0}
  - {position: [-5.05, 5.15, 2.5], yaw_deg: 21.0}
  - {position: [5.25, 5.8, 3.1], yaw_deg: -1.0}
  - {position: [7.75, 1.8, 4.6], yaw_deg: -158.0}
  - {position: [-2.1, -1.55, 4.25], yaw_deg: -165.0}
