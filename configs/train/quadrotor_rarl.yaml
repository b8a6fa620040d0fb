# RARL (Pinto et al. 2017) on the quadrotor (REFERENCE.md 3 and 4): one adversary network of the protagonist's
# architecture outputs roll and pitch torques (its action in [-1, 1]^3 scaled to task.env.disturbance_bound, half the
# torque bound; yaw off as for HJARL), rewarded with -r; 10 protagonist updates, then 10 adversary updates, and again.
# PPO settings and budget as quadrotor_hjarl.yaml. The bound, measured (seed 1, 1e7 steps, mean length under random
# HJ / random / constant): at 2 x the torque bound (the HJ disturbance's largest level) and at 1 x the adversary
# learns within its first 10 updates to crash the protagonist in 3-4 steps, which never learns to fly (every training
# episode crashes; 79 / 98 / 89 at 2 x); at 0.5 x it flies 318 / 967 / 678.
run:
  name: quadrotor_rarl
  seed: 1
  total_steps: 10000000
  workers: 1
  output_dir: results/train/quadrotor_rarl
  checkpoint_every: 10
  value_function_dir: results/value_functions
  solve_config: configs/quadrotor.yaml
algorithm: rarl
task:
  name: quadrotor
  env:
    physics_dt: 0.005
    control_substeps: 2
    max_steps: 1000
    integrator: {kind: rk4}
    disturbance_bound: [2.65e-3, 2.65e-3, 7.15e-5]   # 0.5 x the torque bound (see above)
    yaw_disturbance: false
  disturbance:
    kind: external             # the adversary network's torques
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
