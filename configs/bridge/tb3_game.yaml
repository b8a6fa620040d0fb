# hjarl-bridge on two TurtleBot3 Burgers (REFERENCE.md 2): `hjarl-bridge --config configs/bridge/tb3_game.yaml`.
# Keys are the command-line flags with '_' for '-'; a flag given on the command line wins over this file.
# Check the effective options before driving: `hjarl-bridge --config ... --dry-run`.
bridge:
  defender_ns: tb3_0
  attacker_ns: tb3_1
  defender: pursuit                      # rehearsal; an exported policy folder for the real games
  attacker: hj                           # hj | scripted | manual
  value_function: results/value_functions/dubins_1v0   # hjarl-solver solve --config configs/dubins_game.yaml
  # Each Burger's odometry starts where it was switched on: place them at these game-frame poses first.
  defender_start: [0.5, -0.3, 1.57]      # x, y, heading (game frame, m, rad)
  attacker_start: [-0.9, 0.2, 0.0]
  turn_rate: 1.0                         # rad/s, the lowered limit of the real runs (hardware 2.84)
  speed: 0.22                            # m/s
  capture_radius: 0.30
  time_limit: 15.0
  destination: [0.6, 0.8, 0.1, 0.3]
  stale_after: 0.5
  estop_topic: rt/hjarl/estop
  log: results/robot_games.jsonl
