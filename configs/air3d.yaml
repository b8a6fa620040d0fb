# The classic 3D aircraft collision avoidance (ToolboxLS / hj_reachability benchmark).
output_dir: results/value_functions
value_functions:
  - name: air3d
    system: air3d
    parameters: {evader_speed: 5.0, pursuer_speed: 5.0, evader_max_turn: 1.0, pursuer_max_turn: 1.0, collision_radius: 5.0}
    grid:
      lo: [-6.0, -10.0, 0.0]
      hi: [20.0, 10.0, 6.283185307179586]
      points: [51, 40, 50]
      periodic: [false, false, true]
    mode: brt
    time: {horizon: 2.8}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
