# HJARL on the reach-avoid game with Dubins cars as on the TurtleBot3 Burgers (REFERENCE.md 2 and 4): the policy
# turns the defender (one action in [-1, 1], x 1 rad/s), the HJ attacker of the 3D 1v0 value function turns the
# attacker (bang-bang on dV/dth; towards the destination where the BRT is saturated). Both drive at 0.22 m/s,
# 20 Hz, 15 s, capture radius 0.30 m. Value functions: `hjarl-solver solve -c configs/dubins_game.yaml`.
# PPO as the authors trained the games (Stable-Baselines3, as configs/train/sig_hjarl.yaml): 64-64 tanh, lr 3e-4
# (constant), 2048 steps x 4 envs, minibatch 64, 15 epochs, gamma 0.99, lambda 0.95, clip 0.2, no entropy bonus,
# value coefficient 0.5, grad-norm 0.5, stop the update when approx KL > 1.5 x 0.01; 2e7 steps (the Dubins budget).
run:
  name: dubins_hjarl
  seed: 1
  total_steps: 20000000
  workers: 1                 # + the learner thread: 2 threads on this 2-core machine
  output_dir: results/train/dubins_hjarl
  checkpoint_every: 50
  value_function_dir: results/value_functions
  solve_config: configs/dubins_game.yaml
algorithm: hjarl
task:
  name: reach_avoid_dubins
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
rollout:
  num_envs: 4
  num_steps: 2048
policy:
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  activation: tanh
  log_std_init: 0.0
  normalize_observations: false   # SB3's default (no VecNormalize): raw positions and headings, all within +-pi
  normalize_rewards: false
ppo:
  learning_rate: 3.0e-4
  anneal_lr: false           # SB3's constant rate
  gamma: 0.99
  gae_lambda: 0.95
  num_minibatches: 128       # minibatch 64
  update_epochs: 15
  clip_coef: 0.2
  clip_vloss: false          # SB3: clip_range_vf None
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.01
  target_kl_factor: 1.5
evaluation:
  episodes: 200
  seed: 777
