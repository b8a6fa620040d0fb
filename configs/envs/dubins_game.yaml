# The reach-avoid game with Dubins cars as on the TurtleBot3 Burgers (REFERENCE.md 2): the policy turns the
# defender; the attacker turns bang-bang on the 1v0 value function of configs/dubins_game.yaml.
task:
  name: reach_avoid_dubins
  seed: 0
  env:
    speed: 0.22                # m/s, both cars
    attacker_max_turn: 1.0     # rad/s (the robots' lowered limit; hardware 2.84)
    defender_max_turn: 1.0
    capture_radius: 0.30
    destinations: [[0.6, 0.8, 0.1, 0.3]]
    dt: 0.05                   # 20 Hz
    max_steps: 300             # 15 s
    arena_half_width: 1.1      # the 2 m x 2 m arena (the value function's grid)
  disturbance:
    kind: hj_attacker
    value_function_1v0: dubins_1v0
