# HJARL on the one-vs-one reach-avoid game with single integrators (REFERENCE.md 1 and 4): the policy drives the
# defender, the HJ attacker of the solved value functions drives the attacker (1v1 gradient inside the
# reach-avoid set, 1v0 outside). Value functions: `hjarl-solver solve -c configs/sig_game.yaml`.
# PPO as the authors trained it (Stable-Baselines3): 64-64 tanh, lr 3e-4, 2048 steps x 4 envs, minibatch 64,
# 15 epochs, lambda 0.95, clip 0.2, no entropy bonus, value coefficient 0.5, grad-norm 0.5, stop the update when
# approx KL > 1.5 x 0.01; 1e7 steps. Seven settings differ from theirs (measured over seeds 1-3 on the 39x39 capture
# maps against the HJ attacker: recall of the HJ defender-win starts at (0.5, 0) / (0, 0) / (-0.5, -0.5) went from
# 0.979-0.990 / 0.952-0.979 / 0.887-0.962 with the authors' settings to 0.985-0.987 / 0.982-0.988 / 0.947-0.967 with
# the first four, 0.985-0.989 / 0.980-0.988 / 0.969-0.974 with the first five, and 0.988-0.990 / 0.988 /
# 0.986-0.988 with all seven (seeds 4-8: 0.988-0.990 / 0.987-0.988 / 0.985-0.988; the optimal HJ defender: 0.990 /
# 0.989 / 0.988)):
#   gamma 0.999 (their 0.99): a game from (-0.5, -0.5) lasts ~180 steps, and 0.99^180 = 0.16 left little of the
#     +-200 outcome against the per-step distance term;
#   distance_reward_weight 0.1 (their 1): the per-step -|pA - pD| pulls towards pure pursuit, the outcome is the task;
#   anneal_lr true (their constant rate) and log_std_final -2.5 (a cap on the log-std falling linearly from 0 to
#     -2.5 over the run): less noise late in training for the policy to refine its heading near the HJ boundary;
#   boundary_starts (an HJ-informed curriculum): a quarter of the episodes start where 0 <= V_1v1 < 0.05, the
#     defender's side of the HJ boundary, where the learned heading was off by ~20 degrees (the rest uniform);
#   observation: relative (theirs: the raw positions): pA - pD, |pA - pD| and both positions relative to the
#     destination's centre are appended, the geometry (Apollonius circle, distances to the destination) the optimal
#     defender is a function of; alone it lifted (-0.5, -0.5) to 0.988 / 0.988 / 0.964 (seeds 4-5: 0.975, 0.964,
#     the late policy drifting off);
#   num_envs 8 (their 4): 16384 steps per update (minibatch 128), half as many, less noisy updates; alone 0.978-0.984
#     at (-0.5, -0.5), and with the relative observation it keeps the late policy from drifting.
# The authors' settings: --set ppo.gamma=0.99 --set task.env.distance_reward_weight=1 --set ppo.anneal_lr=false
# --set task.env.boundary_starts.fraction=0 --set task.env.observation=positions --set rollout.num_envs=4, and drop
# policy.log_std_final. Further options (measured, not better; docs in reach_avoid_sig.hpp): distance_reward:
# potential, defender_action: circle, boundary_starts side: both.
run:
  name: sig_hjarl
  seed: 1
  total_steps: 10000000
  workers: 1                 # + the learner thread: 2 threads on this 2-core machine
  output_dir: results/train/sig_hjarl
  checkpoint_every: 50
  value_function_dir: results/value_functions
  solve_config: configs/sig_game.yaml
algorithm: hjarl
task:
  name: reach_avoid_sig
  env:
    attacker_speed: 1.0
    defender_speed: 1.5
    capture_radius: 0.1
    destinations: [[0.6, 0.8, 0.1, 0.3]]
    defender_action: disk      # the HJ model's set (REFERENCE.md 1 fix)
    distance_reward_weight: 0.1   # per-step reward -0.1 |pA - pD| (the authors': 1)
    observation: relative      # + pA - pD, |pA - pD|, pA and pD relative to the destination (theirs: positions)
    boundary_starts: {fraction: 0.25, band: 0.05, side: defender, value_function: sig_1v1}
    dt: 0.005
    max_steps: 2000
  disturbance:
    kind: hj_attacker
    value_function_1v1: sig_1v1
    value_function_1v0: sig_1v0
rollout:
  num_envs: 8                # 16384 steps per update (theirs: 4)
  num_steps: 2048
policy:
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  activation: tanh
  log_std_init: 0.0
  log_std_final: -2.5        # the log-std is capped on a line from 0 to -2.5 over the run (off when absent)
  normalize_observations: false   # SB3's default (no VecNormalize): every entry within [-2.9, 2.9]
  normalize_rewards: false
ppo:
  learning_rate: 3.0e-4
  anneal_lr: true            # linearly to 0 over the run (SB3: constant)
  gamma: 0.999               # (SB3 / the authors: 0.99)
  gae_lambda: 0.95
  num_minibatches: 128       # minibatch 128 (theirs: 64 of 8192)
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
