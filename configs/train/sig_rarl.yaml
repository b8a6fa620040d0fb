# RARL (Pinto et al. 2017) on the one-vs-one reach-avoid game with single integrators (REFERENCE.md 1 and 4): the
# policy drives the defender, one adversary network of the same architecture drives the attacker (its action in
# [-1, 1]^2, scaled to the attacker's speed by ExternalDisturbance), rewarded with -r; 10 protagonist updates, then
# 10 adversary updates, and again. PPO as the authors trained it (sig_hjarl.yaml): 64-64 tanh, lr 3e-4,
# 2048 steps x 4 envs, minibatch 64, 15 epochs, lambda 0.95, clip 0.2, no entropy bonus, value
# coefficient 0.5, grad-norm 0.5, stop the update when approx KL > 1.5 x 0.01; 1e7 steps. The value functions
# (run.value_function_dir) are not needed to train; `hjarl-eval capture-map` uses them to evaluate.
# The PPO and observation settings are sig_hjarl.yaml's (gamma 0.999, distance weight 0.1, annealed rate, log-std
# cap -2.5, relative observation, 8 envs; its header says why): methods differ only in what plays the attacker.
# HJARL's HJ-informed start curriculum (boundary_starts) is part of the HJ guidance and stays HJARL's. The authors'
# settings: see sig_hjarl.yaml.
run:
  name: sig_rarl
  seed: 1
  total_steps: 10000000
  workers: 1                 # + the learner thread: 2 threads on this 2-core machine
  output_dir: results/train/sig_rarl
  checkpoint_every: 50
  value_function_dir: results/value_functions
  solve_config: configs/sig_game.yaml
algorithm: rarl
task:
  name: reach_avoid_sig
  env:
    attacker_speed: 1.0
    defender_speed: 1.5
    capture_radius: 0.1
    destinations: [[0.6, 0.8, 0.1, 0.3]]
    defender_action: disk      # the HJ model's set (REFERENCE.md 1 fix)
    distance_reward_weight: 0.1   # as sig_hjarl.yaml (the authors': 1)
    observation: relative      # as sig_hjarl.yaml (the authors': positions)
    dt: 0.005
    max_steps: 2000
  disturbance:
    kind: external             # the adversary network's action in [-1, 1]^2, scaled: the attacker's velocity
rollout:
  num_envs: 8                # as sig_hjarl.yaml (the authors': 4)
  num_steps: 2048
policy:
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  activation: tanh
  log_std_init: 0.0
  log_std_final: -2.5        # as sig_hjarl.yaml
  normalize_observations: false   # SB3's default (no VecNormalize): every entry within [-2.9, 2.9]
  normalize_rewards: false
ppo:
  learning_rate: 3.0e-4
  anneal_lr: true            # as sig_hjarl.yaml (SB3: constant)
  gamma: 0.999               # as sig_hjarl.yaml (SB3 / the authors: 0.99)
  gae_lambda: 0.95
  num_minibatches: 128       # minibatch 128, as sig_hjarl.yaml
  update_epochs: 15
  clip_coef: 0.2
  clip_vloss: false          # SB3: clip_range_vf None
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.01
  target_kl_factor: 1.5
adversary:                   # the attacker's velocity; same architecture and PPO settings as the protagonist
  protagonist_updates: 10
  adversary_updates: 10
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  log_std_init: 0.0
  learning_rate: 3.0e-4
evaluation:
  episodes: 200
  seed: 777
