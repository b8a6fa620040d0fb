# RARL (Pinto et al. 2017) on the reach-avoid game with Dubins cars (REFERENCE.md 2 and 4): the policy turns the
# defender, one adversary network of the same architecture turns the attacker (its action in [-1, 1], scaled to the
# attacker's 1 rad/s by ExternalDisturbance), rewarded with -r; 10 protagonist updates, then 10 adversary updates,
# and again. PPO as dubins_hjarl.yaml (the authors' game settings); 2e7 steps. The value functions
# (run.value_function_dir) are not needed to train; the evaluation against the HJ attacker uses them.
run:
  name: dubins_rarl
  seed: 1
  total_steps: 20000000
  workers: 1                 # + the learner thread: 2 threads on this 2-core machine
  output_dir: results/train/dubins_rarl
  checkpoint_every: 50
  value_function_dir: results/value_functions
  solve_config: configs/dubins_game.yaml
algorithm: rarl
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
    kind: external             # the adversary network's action in [-1, 1], scaled: the attacker's turn rate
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
adversary:                   # the attacker's turn rate; same architecture and PPO settings as the protagonist
  protagonist_updates: 10
  adversary_updates: 10
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  log_std_init: 0.0
  learning_rate: 3.0e-4
evaluation:
  episodes: 200
  seed: 777
