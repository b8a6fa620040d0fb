# PPO on Gymnasium's Pendulum-v1, the learner's sanity check (issue 5): mean return >= -300 over 100
# deterministic evaluation episodes within 500k steps. Hyper-parameters of RL Baselines3 Zoo's PPO for
# Pendulum-v1 (4 envs x 1024 steps, gamma 0.9, lr 1e-3, 10 epochs, minibatch 64), without gSDE.
run:
  name: pendulum_ppo
  seed: 1
  total_steps: 500000
  workers: 1                 # + the learner thread: 2 threads on this 2-core machine
  output_dir: results/train/pendulum_ppo
  checkpoint_every: 25       # updates
algorithm: ppo
task:
  name: pendulum
  env:
    max_steps: 200
  disturbance:
    kind: none
rollout:
  num_envs: 4                # over all workers
  num_steps: 1024            # per environment per update: 4096 steps per update
policy:
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  activation: tanh
  log_std_init: 0.0
  normalize_observations: true
  normalize_rewards: true
ppo:
  learning_rate: 1.0e-3
  anneal_lr: true
  gamma: 0.9
  gae_lambda: 0.95
  num_minibatches: 64        # minibatch 64
  update_epochs: 10
  clip_coef: 0.2
  clip_vloss: false
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
evaluation:
  episodes: 100
  seed: 777
