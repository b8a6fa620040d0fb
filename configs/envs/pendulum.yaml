# Gymnasium's Pendulum-v1 (the learner's sanity task), without an adversary.
task:
  name: pendulum
  seed: 0
  env:
    g: 10.0
    max_torque: 2.0
    max_steps: 200
  disturbance:
    kind: none
