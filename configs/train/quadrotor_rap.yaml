# RAP (Vinitsky et al. 2020) on the quadrotor (REFERENCE.md 3 and 4): as quadrotor_rarl.yaml with a population of
# 2 adversary networks (the authors' runs), one drawn uniformly per episode, each trained on its own episodes.
# The adversaries' bound is RARL's, half the torque bound (at 2 x every training episode crashed: 64 / 90 / 61 under
# random HJ / random / constant; at 0.5 x 306 / 967 / 588; seed 1, 1e7 steps).
run:
  name: quadrotor_rap
  seed: 1
  total_steps: 10000000
  workers: 1
  output_dir: results/train/quadrotor_rap
  checkpoint_every: 10
  value_function_dir: results/value_functions
  solve_config: configs/quadrotor.yaml
algorithm: rap
task:
  name: quadrotor
  env:
    physics_dt: 0.005
    control_substeps: 2
    max_steps: 1000
    integrator: {kind: rk4}
    disturbance_bound: [2.65e-3, 2.65e-3, 7.15e-5]   # 0.5 x the torque bound, as quadrotor_rarl.yaml
    yaw_disturbance: false
  disturbance:
    kind: external             # the drawn adversary network's torques
rollout:
  num_envs: 32
  num_steps: 2048
policy:
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  activation: tanh
  log_std_init: -0.5
  normalize_observations: true
  normalize_rewards: false
ppo:
  learning_rate: 3.0e-4
  critic_learning_rate: 1.0e-3
  anneal_lr: false
  gamma: 0.99
  gae_lambda: 0.95
  num_minibatches: 1024      # minibatch 64
  update_epochs: 10
  clip_coef: 0.2
  clip_vloss: false
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
adversary:                   # roll and pitch torques within task.env.disturbance_bound; the protagonist's architecture
  count: 2
  protagonist_updates: 10
  adversary_updates: 10
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  log_std_init: -0.5
  learning_rate: 3.0e-4
evaluation:
  episodes: 30
  seed: 777
stats:
  level_edges: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.01]
