# The one-vs-one reach-avoid game with single integrators (REFERENCE.md 1): the policy drives the defender,
# the HJ attacker of the value functions of configs/sig_game.yaml drives the attacker.
task:
  name: reach_avoid_sig
  seed: 0
  env:
    attacker_speed: 1.0        # the solve's attacker_speed / defender_speed / capture_radius / destinations
    defender_speed: 1.5
    capture_radius: 0.1
    destinations: [[0.6, 0.8, 0.1, 0.3]]   # [x_min, x_max, y_min, y_max]
    defender_action: disk      # |a| <= 1, the HJ model's set (box: the authors' per-axis clipping)
    dt: 0.005                  # 200 Hz
    max_steps: 2000            # 10 s
  disturbance:
    kind: hj_attacker
    value_function_1v1: sig_1v1   # 1v1 gradient inside the reach-avoid set
    value_function_1v0: sig_1v0   # 1v0 gradient outside it
