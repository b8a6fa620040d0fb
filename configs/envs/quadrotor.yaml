# Quadrotor stabilisation (REFERENCE.md 3) with the HJARL curriculum: a disturbance level drawn per episode
# from p(i) ~ exp(-E_i / T) over the 21 levels of configs/quadrotor.yaml (value functions quadrotor_level0.00
# ... quadrotor_level2.00), then the HJ worst-case torque of that level at every physics step.
task:
  name: quadrotor
  seed: 0
  env:
    physics_dt: 0.005          # 200 Hz physics
    control_substeps: 2        # 100 Hz control
    max_steps: 1000            # 10 s
    integrator: {kind: rk4}    # fixed-step RK4: same arithmetic as arkode_rk4 without SUNDIALS' overhead
    disturbance_bound: [1.06e-2, 1.06e-2, 2.86e-4]   # 2 x the HJ torque bound: the top level
    yaw_disturbance: false     # HJ disturbances act as roll and pitch torques
  disturbance:
    kind: hj_boltzmann
    value_function: quadrotor
    levels: {from: 0.0, to: 2.0, count: 21}   # as in configs/quadrotor.yaml
    temperature: 1.0           # the authors' T; energies default to the levels
