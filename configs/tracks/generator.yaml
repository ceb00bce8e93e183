# Track generators and track checks (agileflight/tracks/spline.py, uniform.py, validate.py).
# Sized for an indoor racing arena like SplitS's: 24 x 17 x 6 m, gates of 1.5 m.
# The paper's symbols are in the comments (appendix "Spline-Based Track Generation").

spline:                           # the informed generator (paper's Algorithm)
  bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]   # B: xmin ymin zmin xmax ymax zmax [m]
  gate_size: 1.5                  # inner opening [m]
  frame_width: 0.25               # gate height h_g = gate_size + 2 frame_width = 2 m
  num_gates: [6, 8]               # N_g, drawn uniformly per track
  num_control_points: [4, 7]      # N_c, drawn uniformly per attempt
  control_spacing_min: 5.0        # d_min: horizontal spacing of control points [m]
  boundary_padding: 2.0           # delta_b [m]
  smoothing: 0.0                  # s of splprep (0: interpolate the control points)
  degree: 3                       # k of splprep
  gate_spacing_min: 3.0           # d_g_min [m]
  kappa_max: 1.5                  # maximum spline curvature [1/m] (turn radius >= 0.67 m)
  reach_kappa_max: 2.0            # ours: sharpest Hermite turn between consecutive gates [1/m]
  clearance: 0.25                 # ours: drone radius; spline to every frame and to the bounds [m]
  start_distance: 2.0             # start this far behind gate 0 [m]
  max_attempts: 1000              # M
  point_tries: 50                 # draws per control point before an attempt gives up
  arc_length_samples: 256         # trapezoid nodes of the arc-length integral (periodic: converges fast)
  spline_points: 256              # spline samples stored with the track (equal arc length)

uniform:                          # the ablation baseline: uniform gates, same spacing/bounds checks
  bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]
  gate_size: 1.5
  frame_width: 0.25
  num_gates: [6, 8]
  boundary_padding: 2.0
  gate_spacing_min: 3.0
  start_distance: 2.0
  max_attempts: 1000

checks:                           # `agileflight tracks check` and check_track(); loose enough
  num_gates: [3, 16]              #   for SplitS (gates 3 and 4 stacked 1.98 m apart) and for
  gate_spacing_min: 1.9           #   every spline track the generator accepts
  boundary_padding: 2.0
  frame_width: 0.25
  kappa_max: 1.5
  reach_kappa_max: 2.0
  clearance: 0.25

spline_wide:                      # the informed algorithm with looser limits: tighter turns,
  bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]   #   more gates, closer gates (training mix only)
  gate_size: 1.5
  frame_width: 0.25
  num_gates: [6, 10]
  num_control_points: [4, 9]
  control_spacing_min: 3.5
  boundary_padding: 2.0
  smoothing: 0.0
  degree: 3
  gate_spacing_min: 2.0
  kappa_max: 3.0                  # turn radius >= 0.33 m
  reach_kappa_max: 4.0
  clearance: 0.25
  start_distance: 2.0
  max_attempts: 1000
  point_tries: 50
  arc_length_samples: 256
  spline_points: 256

families:                         # agileflight/tracks/families.py: fourier, lissajous, polygon, elements
  bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]
  gate_size: 1.5
  frame_width: 0.25
  boundary_padding: 2.0
  num_gates: [6, 10]              # curve families
  gate_spacing_min: 1.9           # the flyable spacing of `checks`
  clearance: 0.25
  start_distance: 2.0
  fill: [0.6, 1.0]                # fraction of the padded arena a curve spans, per axis
  altitude_range: [0.0, 2.5]      # peak-to-peak altitude change of a curve [m]
  corner_radius: [0.6, 2.0]       # polygon corners [m]
  polygon_vertices: [3, 6]
  element_vertices: [3, 5]
  stack_spacing: [2.0, 2.5]       # split-S: vertical spacing of the two stacked gates [m]
  max_attempts: 500
  curve_samples: 512

elements_wide:                    # the racing elements with more tight corners and hairpins (training
  bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]   #   mix only): tracks people design turn hard
  gate_size: 1.5                  #   between close gates more often than `families` does
  frame_width: 0.25
  boundary_padding: 2.0
  num_gates: [6, 10]
  gate_spacing_min: 1.9
  clearance: 0.25
  start_distance: 2.0
  element_vertices: [3, 5]
  stack_spacing: [2.0, 2.5]
  element_weights: [0.25, 0.3, 0.25, 0.2]   # gate, slalom, s-bend, ladder
  corner_weights: [0.15, 0.35, 0.15, 0.35, 0.0, 0.0]  # none, tight, split-s, hairpin, loop, turnaround
  hairpin_width: [2.5, 4.0]       # [m] the second gate of a hairpin beside the first
  max_attempts: 500

elements_loops:                   # elements_wide with loops as well (training mix only): a U-turn beyond
  bounds: [-10.0, -8.0, 0.0, 14.0, 9.0, 6.0]   #   a gate, back through one beside it, so that the
  gate_size: 1.5                  #   next gate lies behind the last, as on the lobes of a figure
  frame_width: 0.25
  boundary_padding: 2.0
  num_gates: [6, 10]
  gate_spacing_min: 1.9
  clearance: 0.25
  start_distance: 2.0
  element_vertices: [3, 5]
  stack_spacing: [2.0, 2.5]
  element_weights: [0.5, 0.2, 0.2, 0.1]     # gate, slalom, s-bend, ladder
  corner_weights: [0.05, 0.15, 0.1, 0.15, 0.55, 0.0]  # none, tight, split-s, hairpin, loop, turnaround
  hairpin_width: [2.5, 4.0]       # [m] the second gate of a hairpin beside the first
  loop_reach: [1.5, 4.0]          # [m] a loop's first gate before the corner
  loop_width: [2.0, 5.0]          # [m] its second gate beside the first
  loop_return: [1.0, 6.0]         # [m] and this far back from the corner
  turnaround_reach: [0.5, 3.0]    # [m] a turnaround's gate before the corner (weight 0 here)
  turnaround_width: [1.5, 3.0]    # [m] and beside the way in, facing back
  max_attempts: 500
