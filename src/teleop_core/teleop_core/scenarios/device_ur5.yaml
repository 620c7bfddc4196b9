# A 3D Systems Touch (3 translational axes, 3.3 N peak) moves a Universal Robots UR5 (6 joints,
# no redundancy: the position and the held orientation take all six) in the UR5's task space,
# over the paper's delays; the hand traces a 3-D path in the Touch's workspace, scaled by 3.
# Task-space P+d (ts_pd). SI units.
name: device_ur5
description: Touch at the master, a UR5 at the slave, task-space P+d, the paper's delays
duration_s: 20.0
plant_dt_s: 0.001
control_period_s: 0.001
plant:
  engine: pinocchio                 # the Panda's; the device runs on its own (generic) engine
master:
  model: device
  device: touch                     # docs/devices.md: box 160 x 120 x 70 mm, 3.3 N peak
  q0_rad: [0.0, 0.0, 0.0]           # [m] the handle at the workspace's centre
  qd0_rad_s: [0.0, 0.0, 0.0]        # [m/s]
slave:
  model: urdf
  urdf: ur5
  joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
           wrist_3_joint]
  tip_frame: tool0
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qd0_rad_s: [0, 0, 0, 0, 0, 0]
  torque_limit_nm: []               # the URDF's: 150 N m (shoulder, elbow), 28 N m (wrists)
controller:
  name: ts_pd
mapping:
  position_scale: 3.0               # 1 cm at the device: 3 cm at the Panda's tip
  rotation_rpy_rad: [0.0, 0.0, 0.0] # the device frame is aligned with the Panda's base
  offset_m: []                      # the device's centre on the Panda's initial tip
  force_scale: 0.3                  # the Touch gives 3.3 N: power gain k_f / s = 0.1
operator:                           # a hand on the handle: F_h = b_h v + k_h (x - x_0(t))
  stiffness_n_per_m: 200.0
  damping_n_s_per_m: 5.0
  rest_point_m: [0.0, 0.0, 0.0]
  force:
    amplitude_n: [0.0, 0.0, 0.0]
  path:                             # x_0(t): a Lissajous curve inside the workspace
    amplitude_m: [0.03, 0.03, 0.015]
    frequency_hz: [0.1, 0.15, 0.125]
    phase_rad: [0.0, 1.571, 0.0]
    start_s: 1.0
environment:                        # free motion
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 0.0
  rest_point_m: [0.0, 0.0, 0.0]
