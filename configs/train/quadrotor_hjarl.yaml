# HJARL on the quadrotor (REFERENCE.md 3 and 4): per episode a disturbance level drawn from the Boltzmann
# distribution over the 21 levels (T = 1), then the HJ worst-case roll/pitch torque of that level at every
# physics step. Value functions: `hjarl-solver solve -c configs/quadrotor.yaml` (quadrotor_level0.00 ..
# quadrotor_level2.00; ~4 min on 2 cores). PPO as the authors trained it: 64-64 tanh, actor lr 3e-4, critic
# lr 1e-3, log-std -0.5, gamma 0.99, clip 0.2, entropy 0.01, 10 epochs, minibatch 64, 32 envs x 2048 steps;
# 1e7 steps.
run:
  name: quadrotor_hjarl
  seed: 1
  total_steps: 10000000
  workers: 1
  output_dir: results/train/quadrotor_hjarl
  checkpoint_every: 10
  value_function_dir: results/value_functions
  solve_config: configs/quadrotor.yaml
algorithm: hjarl
task:
  name: quadrotor
  env:
    physics_dt: 0.005
    control_substeps: 2
    max_steps: 1000
    integrator: {kind: rk4}
    disturbance_bound: [1.06e-2, 1.06e-2, 2.86e-4]
    yaw_disturbance: false
  disturbance:
    kind: hj_boltzmann
    value_function: quadrotor
    levels: {from: 0.0, to: 2.0, count: 21}
    temperature: 1.0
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
evaluation:
  episodes: 30
  seed: 777
stats:
  level_edges: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.01]
