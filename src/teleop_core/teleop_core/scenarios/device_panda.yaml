# The project's main case: an operator holds a Force Dimension omega.3 (3 translational axes,
# 12 N) and moves a Franka Emika Panda (7 joints) in the Panda's task space, over the paper's
# asymmetric time-varying delays. The hand traces a 3-D Lissajous path in the device's
# workspace; the device's motion, scaled by 3, is the Panda tip's command (the map's offset
# puts the device's centre on the Panda's initial tip), the Panda's tip holds its orientation,
# its seventh degree of freedom keeps the initial posture in the null space, and the device
# feels the task-space coupling force. Task-space P+d (ts_pd). SI units.
name: device_panda
description: omega.3 at the master, a Panda at the slave, task-space P+d, the paper's delays
duration_s: 20.0
plant_dt_s: 0.001
control_period_s: 0.001
plant:
  engine: pinocchio                 # the Panda's; the device runs on its own (generic) engine
master:
  model: device
  device: omega3                    # docs/devices.md: cylinder 160 x 110 mm, 12 N
  q0_rad: [0.0, 0.0, 0.0]           # [m] the handle at the workspace's centre
  qd0_rad_s: [0.0, 0.0, 0.0]        # [m/s]
slave:
  model: urdf
  urdf: panda
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7]
  tip_frame: panda_hand_tcp
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # the ready pose
  qd0_rad_s: [0, 0, 0, 0, 0, 0, 0]
  torque_limit_nm: []               # the URDF's effort limits
controller:
  name: ts_pd
mapping:
  position_scale: 3.0               # 1 cm at the device: 3 cm at the Panda's tip
  rotation_rpy_rad: [0.0, 0.0, 0.0] # the device frame is aligned with the Panda's base
  offset_m: []                      # the device's centre on the Panda's initial tip
  force_scale: 1.0                  # power gain k_f / s = 1/3: the map only removes energy
operator:                           # a hand on the handle: F_h = b_h v + k_h (x - x_0(t))
  stiffness_n_per_m: 200.0
  damping_n_s_per_m: 5.0
  rest_point_m: [0.0, 0.0, 0.0]
  force:
    amplitude_n: [0.0, 0.0, 0.0]
  path:                             # x_0(t): a Lissajous curve inside the workspace
    amplitude_m: [0.03, 0.03, 0.02]
    frequency_hz: [0.1, 0.15, 0.125]
    phase_rad: [0.0, 1.571, 0.0]
    start_s: 1.0
environment:                        # free motion
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 0.0
  rest_point_m: [0.307, 0.0, 0.487]
