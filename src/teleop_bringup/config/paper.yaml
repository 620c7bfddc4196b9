# Parameters of the teleoperation graph for scenario 'paper'.
# Every node reads all of them; see teleop-sim --list-parameters for units.
/**:
  ros__parameters:
    name: paper
    description: Bao et al. 2022, section 4, with the defaults of REPRODUCTION.md
    duration_s: 20.0
    plant_dt_s: 0.001
    control_period_s: 0.001
    gravity_m_s2: 9.81
    plant.engine: auto
    plant.joint_limits: true
    plant.mujoco.integrator: implicitfast
    plant.mujoco.solimp:
    - 0.9
    - 0.95
    - 0.001
    - 0.5
    - 2.0
    plant.mujoco.tip_radius_m: 0.01
    master.model: planar
    master.masses_kg:
    - 4.0
    - 0.5
    master.lengths_m:
    - 1.0
    - 1.0
    master.urdf: ''
    master.joints: []
    master.locked_joints: []
    master.locked_positions: []
    master.tip_frame: ''
    master.mjcf: ''
    master.device: generic3
    master.device_mass_kg: []
    master.device_damping_n_s_m: []
    master.device_force_peak_n: 0.0
    master.device_resolution_m: []
    master.viscous_friction:
    - 0.5
    master.coulomb_friction:
    - 0.2
    master.q0_rad:
    - 0.7853981633974483
    - 0.7853981633974483
    master.qd0_rad_s:
    - 0.0
    - 0.0
    master.torque_limit_nm: []
    slave.model: planar
    slave.masses_kg:
    - 3.4
    - 0.25
    slave.lengths_m:
    - 1.0
    - 1.0
    slave.urdf: ''
    slave.joints: []
    slave.locked_joints: []
    slave.locked_positions: []
    slave.tip_frame: ''
    slave.mjcf: ''
    slave.device: generic3
    slave.device_mass_kg: []
    slave.device_damping_n_s_m: []
    slave.device_force_peak_n: 0.0
    slave.device_resolution_m: []
    slave.viscous_friction:
    - 0.5
    slave.coulomb_friction:
    - 0.2
    slave.q0_rad:
    - 1.0471975511965976
    - 0.7853981633974483
    slave.qd0_rad_s:
    - 0.0
    - 0.0
    slave.torque_limit_nm: []
    operator.stiffness_n_per_m: 10.0
    operator.damping_n_s_per_m: 2.0
    operator.rest_point_m:
    - 0.707
    - 1.707
    operator.set_point_travel_m: []
    operator.force.amplitude_n:
    - 1.0
    - 1.0
    operator.force.t_rise_start_s: 2.0
    operator.force.t_rise_end_s: 3.0
    operator.force.t_fall_start_s: 7.0
    operator.force.t_fall_end_s: 8.0
    operator.path.amplitude_m: []
    operator.path.frequency_hz: []
    operator.path.phase_rad: []
    operator.path.start_s: 0.0
    environment.stiffness_n_per_m: 10.0
    environment.damping_n_s_per_m: 2.5
    environment.rest_point_m:
    - 0.5
    - 0.866
    environment.wall.enabled: false
    environment.wall.point_m:
    - 0.5
    - 0.0
    - 0.4
    environment.wall.normal:
    - -1.0
    - 0.0
    - 0.0
    environment.wall.stiffness_n_per_m: 5000.0
    environment.wall.damping_n_s_per_m: 50.0
    delay.forward.kind: sinusoid
    delay.forward.offset_s: 0.3
    delay.forward.amplitudes_s:
    - 0.1
    delay.forward.frequencies_rad_s:
    - 1.0
    delay.forward.phases_rad:
    - 0.0
    delay.forward.trace_file: ''
    delay.forward.jitter_amplitude_s: 0.0
    delay.forward.jitter_correlation_s: 0.05
    delay.forward.seed: 0
    delay.backward.kind: sinusoid
    delay.backward.offset_s: 0.2
    delay.backward.amplitudes_s:
    - 0.1
    delay.backward.frequencies_rad_s:
    - 1.5
    delay.backward.phases_rad:
    - 1.0
    delay.backward.trace_file: ''
    delay.backward.jitter_amplitude_s: 0.0
    delay.backward.jitter_correlation_s: 0.05
    delay.backward.seed: 0
    delay.scale: 1.0
    delay.semantics: sample
    delay.packet.loss_probability: 0.0
    delay.packet.ordering: fifo
    delay.packet.seed: 0
    controller.name: proposed
    controller.proposed.error_damping: 0.1
    controller.proposed.damping:
    - 10.0
    controller.proposed.stiffness:
    - 5.0
    controller.proposed.lambda_w: 1.0
    controller.proposed.lambda_b: 1.0
    controller.proposed.leak_w: 1.0
    controller.proposed.leak_b: 1.0
    controller.proposed.kappa: smooth
    controller.proposed.kappa_eps: 0.01
    controller.proposed.rbf_nodes: 7
    controller.proposed.rbf_span: 1.5
    controller.proposed.rbf_width: 1.0
    controller.proposed.force_compensation: as_printed
    controller.nuno.damping:
    - 10.0
    controller.nuno.stiffness:
    - 5.0
    controller.nuno.gravity_compensation: true
    controller.case1.damping:
    - 10.0
    controller.case1.stiffness:
    - 5.0
    controller.case1.gravity_model_scale: 1.0
    controller.case2.damping:
    - 10.0
    controller.case2.stiffness:
    - 5.0
    controller.case2.adaptation_rate: 1.0
    controller.case2.leakage: 0.0
    controller.case2.initial_fraction: 0.0
    controller.case2.force_compensation: as_printed
    controller.case3.damping:
    - 10.0
    controller.case3.stiffness:
    - 5.0
    controller.case3.derivative:
    - 2.0
    controller.case3.lambda_theta: 1.0
    controller.case3.leak: 1.0
    controller.case3.membership_count: 3
    controller.case3.membership_span: 1.5
    controller.case3.membership_width: 1.0
    controller.wave.impedance:
    - 10.0
    controller.wave.damping:
    - 0.0
    controller.wave.delay_rate_scaling: true
    controller.wave.max_wave_gain: 1.0
    controller.wave.wave_filter_hz: 20.0
    controller.wave.drift_gain: 0.0
    controller.wave.gravity_compensation: true
    controller.tdpa.stiffness:
    - 20.0
    controller.tdpa.coupling_damping:
    - 2.0
    controller.tdpa.damping:
    - 1.0
    controller.tdpa.passivity_controller: true
    controller.tdpa.gravity_compensation: true
    controller.fourchannel.stiffness:
    - 100.0
    controller.fourchannel.coupling_damping:
    - 20.0
    controller.fourchannel.damping:
    - 5.0
    controller.fourchannel.force_gain: 1.0
    controller.fourchannel.gravity_compensation: true
    controller.ts_pd.damping:
    - 20.0
    controller.ts_pd.stiffness:
    - 200.0
    controller.ts_pd.gravity_compensation: true
    controller.ts_adaptive.error_damping: 0.1
    controller.ts_adaptive.damping:
    - 20.0
    controller.ts_adaptive.stiffness:
    - 200.0
    controller.ts_adaptive.lambda_w: 1.0
    controller.ts_adaptive.lambda_b: 1.0
    controller.ts_adaptive.leak_w: 1.0
    controller.ts_adaptive.leak_b: 1.0
    controller.ts_adaptive.kappa: smooth
    controller.ts_adaptive.kappa_eps: 0.01
    controller.ts_adaptive.rbf_nodes: 7
    controller.ts_adaptive.rbf_span: 1.0
    controller.ts_adaptive.rbf_width: 0.5
    controller.ts_adaptive.force_compensation: none
    controller.ts_adaptive.gravity_compensation: true
    controller.ts_wave.impedance:
    - 20.0
    controller.ts_wave.damping:
    - 0.0
    controller.ts_wave.delay_rate_scaling: true
    controller.ts_wave.max_wave_gain: 1.0
    controller.ts_wave.wave_filter_hz: 20.0
    controller.ts_wave.drift_gain: 0.0
    controller.ts_wave.gravity_compensation: true
    controller.ts_tdpa.stiffness:
    - 200.0
    controller.ts_tdpa.coupling_damping:
    - 20.0
    controller.ts_tdpa.damping:
    - 1.0
    controller.ts_tdpa.passivity_controller: true
    controller.ts_tdpa.gravity_compensation: true
    controller.ts_fourchannel.stiffness:
    - 200.0
    controller.ts_fourchannel.coupling_damping:
    - 20.0
    controller.ts_fourchannel.damping:
    - 5.0
    controller.ts_fourchannel.force_gain: 1.0
    controller.ts_fourchannel.gravity_compensation: true
    controller.master: '{}'
    controller.slave: '{}'
    mapping.position_scale: 1.0
    mapping.rotation_rpy_rad:
    - 0.0
    - 0.0
    - 0.0
    mapping.offset_m: []
    mapping.force_scale: 1.0
    mapping.clutch_released_s: []
    taskspace.orientation: hold
    taskspace.orientation_stiffness_nm_rad: 50.0
    taskspace.orientation_damping_nm_s_rad: 5.0
    taskspace.posture_stiffness_nm_rad: 10.0
    taskspace.posture_damping_nm_s_rad: 2.0
    taskspace.posture_rad: []
    taskspace.dls_lambda_max: 0.05
    taskspace.dls_manipulability: 0.001
    taskspace.joint_limit_margin_rad: 0.1
    taskspace.joint_limit_stiffness_nm_rad: 100.0
    taskspace.velocity_limit_fraction: 0.9
    taskspace.velocity_limit_damping_nm_s_rad: 10.0
    metrics.settling_band_rad: 0.01
    metrics.settling_band_m: 0.01
    metrics.steady_state_window_s: 5.0
    metrics.divergence_speed_rad_s: 20.0
    metrics.oscillation_window_s: 3.0
    metrics.oscillation_speed_rad_s: 0.1
    metrics.oscillation_cycles: 1
    metrics.oscillation_sustain_ratio: 0.7
    safety.torque_limit_nm: 100.0
    safety.watchdog_timeout_s: 0.2
    safety.safe_damping_nm_s_rad: 2.0
    safety.safe_mode: hold
    safety.hold_stiffness_nm_rad: 50.0
    safety.command_timeout_s: 0.1
    safety.max_position_rad: 100.0
    safety.max_velocity_rad_s: 100.0
    safety.urdf_position_margin_rad: 0.05
    safety.urdf_velocity_factor: 2.0
    safety.max_force_n: 1000.0
    safety.clock_tolerance_s: 1.0
    graph.mode: lockstep
    graph.ros2_control_commands: false
    graph.diagnostics_every: 10
    graph.expected_observers: 0
    graph.startup_timeout_s: 60.0
    graph.step_timeout_s: 10.0
    graph.realtime_priority: 0
    graph.nice: 5
    graph.realtime_reliability: reliable
    graph.plant_sides: both
    graph.plant_per_side: false
    graph.sites: false
    graph.lookahead: true
    graph.lockstep_input: true
    graph.master_from_bag: ''
