# hj_reachability's 4D plane benchmark.
output_dir: results/value_functions
value_functions:
  - name: plane4d
    system: plane4d
    parameters:
      max_turn: 1.0
      min_acceleration: 0.5
      max_acceleration: 1.0
      target_center: [0.0, 0.0, 3.141592653589793, 9.0]
      target_width: [2.0, 2.0, 1.5707963267948966, 1.0]
    grid:
      lo: [-5.0, -10.0, 0.0, 6.0]
      hi: [15.0, 10.0, 6.283185307179586, 12.0]
      points: [31, 31, 31, 31]
      periodic: [false, false, true, false]
    mode: brt
    time: {horizon: 1.0}
    solver: {spatial_scheme: weno5, time_integrator: rk3, dissipation: local, cfl: 0.8}
