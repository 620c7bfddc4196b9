# The paper's simulation (Bao et al., Mathematics 2022, 10, 4675, section 4), with the
# resolutions of REPRODUCTION.md where the text leaves a choice open. SI units throughout.
name: paper
description: Bao et al. 2022, section 4, with the defaults of REPRODUCTION.md
duration_s: 20.0            # [s]
plant_dt_s: 0.001           # [s] RK4 step
control_period_s: 0.001     # [s] controller sampling, zero-order hold on torque
gravity_m_s2: 9.81          # [m/s^2]
plant:
  engine: auto              # builtin: the compiled RK4 of planar arms

master:                     # Table 1
  model: planar
  masses_kg: [4.0, 0.5]
  lengths_m: [1.0, 1.0]
  viscous_friction: [0.5]           # [N m s/rad]  f = 0.5 qdot + 0.2 sign(qdot), every joint
  coulomb_friction: [0.2]           # [N m]
  q0_rad: [0.7853981633974483, 0.7853981633974483]   # [pi/4, pi/4]
  qd0_rad_s: [0.0, 0.0]
  torque_limit_nm: []               # none
slave:
  model: planar
  masses_kg: [3.4, 0.25]
  lengths_m: [1.0, 1.0]
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [1.0471975511965976, 0.7853981633974483]   # [pi/3, pi/4]
  qd0_rad_s: [0.0, 0.0]
  torque_limit_nm: []

operator:                   # F_h = f_h(t) + b_h Xdot_m + k_h (X_m - x_m0)
  stiffness_n_per_m: 10.0
  damping_n_s_per_m: 2.0
  rest_point_m: [0.707, 1.707]
  force:                    # trapezoid on x and y (Figure 4 is missing)
    amplitude_n: [1.0, 1.0]
    t_rise_start_s: 2.0
    t_rise_end_s: 3.0
    t_fall_start_s: 7.0
    t_fall_end_s: 8.0
environment:                # F_e = b_e Xdot_s + k_e (X_s - x_s0)
  stiffness_n_per_m: 10.0
  damping_n_s_per_m: 2.5
  rest_point_m: [0.5, 0.866]   # as printed: the end of the slave's link 1

delay:                      # Figure 3 is missing
  forward:                  # d_m(t) = 0.3 + 0.1 sin(t)          [s], bound 0.4 s
    kind: sinusoid
    offset_s: 0.3
    amplitudes_s: [0.1]
    frequencies_rad_s: [1.0]
    phases_rad: [0.0]
    trace_file: ''
    jitter_amplitude_s: 0.0
    jitter_correlation_s: 0.05
    seed: 0
  backward:                 # d_s(t) = 0.2 + 0.1 sin(1.5 t + 1)  [s], bound 0.3 s
    kind: sinusoid
    offset_s: 0.2
    amplitudes_s: [0.1]
    frequencies_rad_s: [1.5]
    phases_rad: [1.0]
    trace_file: ''
    jitter_amplitude_s: 0.0
    jitter_correlation_s: 0.05
    seed: 0
  scale: 1.0                # factor on both delays
  semantics: sample         # q_sd(t) = q_m(t - d_m(t)) on the sample grid
  packet:
    loss_probability: 0.0
    ordering: fifo
    seed: 0

controller:
  name: proposed
  proposed:                 # law (7), adaptive laws (10)
    error_damping: 0.1      # K_m1 = K_s1
    damping: [10.0]         # K_m = K_s = 10 I (one value: every joint)
    stiffness: [5.0]        # P = 5 I
    lambda_w: 1.0           # Lambda_j1
    lambda_b: 1.0           # Lambda_j2
    leak_w: 1.0             # K_j2
    leak_b: 1.0             # K_j3
    kappa: smooth           # qdot_i / (qdot_i^2 + eps^2)
    kappa_eps: 0.01         # [rad/s]
    rbf_nodes: 7
    rbf_span: 1.5
    rbf_width: 1.0
    force_compensation: as_printed   # + J^T F in (7)
  nuno:                     # Nuno's P+d [24]
    damping: [10.0]
    stiffness: [5.0]
    gravity_compensation: true
  case1:                    # [34], reconstructed: P+d + model gravity
    damping: [10.0]
    stiffness: [5.0]
    gravity_model_scale: 1.0
  case2:                    # [38], reconstructed: P+d + adaptive gravity Y(q) theta + J^T F
    damping: [10.0]
    stiffness: [5.0]
    adaptation_rate: 1.0
    leakage: 0.0
    initial_fraction: 0.0
    force_compensation: as_printed
  case3:                    # [39], reconstructed: PD+d + adaptive normalised fuzzy system
    damping: [10.0]
    stiffness: [5.0]
    derivative: [2.0]
    lambda_theta: 1.0
    leak: 1.0
    membership_count: 3
    membership_span: 1.5
    membership_width: 1.0
  master: {}
  slave: {}

metrics:
  settling_band_rad: 0.01
  settling_band_m: 0.01
  steady_state_window_s: 5.0

safety:                     # limits and input validation (the torque limit applies everywhere)
  torque_limit_nm: 100.0
  watchdog_timeout_s: 0.2
  safe_damping_nm_s_rad: 2.0
  command_timeout_s: 0.1
  max_position_rad: 100.0
  max_velocity_rad_s: 100.0
  max_force_n: 1000.0
  clock_tolerance_s: 1.0

graph:                      # the ROS graph; the monolithic simulation ignores it
  mode: lockstep
  ros2_control_commands: false
  diagnostics_every: 10
  expected_observers: 0
  startup_timeout_s: 60.0
  step_timeout_s: 10.0
  realtime_priority: 0
  nice: 5
  realtime_reliability: reliable
  plant_sides: both
  master_from_bag: ''
