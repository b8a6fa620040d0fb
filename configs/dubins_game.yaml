# The reach-avoid game with Dubins cars as on the TurtleBot3 Burgers (REFERENCE.md section 2).
# The attacker's 1v0 reach value drives its bang-bang turn; the 6D 1v1 game is for coarse grids only
# (28^6 float32 is 1.8 GiB per array and ~10 GiB for a solve).
output_dir: results/value_functions
value_functions:
  - name: dubins_1v0
    system: dubins_1v0
    parameters:
      speed: 0.22
      attacker_max_turn: 1.0
      destinations: [[0.6, 0.8, 0.1, 0.3]]
    grid:
      lo: [-1.1, -1.1, -3.141592653589793]
      hi: [1.1, 1.1, 3.141592653589793]
      points: [100, 100, 200]
      periodic: [false, false, true]
    mode: brt
    time: {horizon: 15.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
