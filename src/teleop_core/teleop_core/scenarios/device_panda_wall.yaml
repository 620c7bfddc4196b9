# An omega.3 drives a Panda's tip into a wall and releases it: MuJoCo contact at the slave
# (the wall 4 cm ahead of the tip in +x), the device at the master on its own engine. The hand
# pushes the handle forward (+x) from 2 s to 7 s with a stiff grip, the Panda's tip meets the
# wall and presses on it; the operator feels the contact through the task-space coupling,
# then lets go. Task-space P+d (ts_pd). SI units.
name: device_panda_wall
description: omega.3 at the master, a Panda pushing a MuJoCo wall at the slave, task-space P+d
duration_s: 10.0
plant_dt_s: 0.001
control_period_s: 0.001
plant:
  engine: mujoco                    # the Panda's and the wall's; the device runs on its own
  mujoco:                           # (generic) engine
    integrator: implicitfast
    tip_radius_m: 0.01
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
operator:                           # the hand pushes the handle forward: the set point moves
  stiffness_n_per_m: 300.0          # 2.5 cm (7.5 cm at the Panda's tip) from 2 s to 3 s, holds
  damping_n_s_per_m: 5.0            # to 7 s, and comes back by 8 s
  rest_point_m: [0.0, 0.0, 0.0]
  set_point_travel_m: [0.025, 0.0, 0.0]
  force:
    amplitude_n: [0.0, 0.0, 0.0]
    t_rise_start_s: 2.0
    t_rise_end_s: 3.0
    t_fall_start_s: 7.0
    t_fall_end_s: 8.0
environment:                        # no spring: the wall is the environment
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 0.0
  rest_point_m: [0.307, 0.0, 0.487]
  wall:
    enabled: true
    point_m: [0.347, 0.0, 0.0]      # 4 cm ahead of the Panda's tip in the ready pose
    normal: [-1.0, 0.0, 0.0]        # facing the arm
    stiffness_n_per_m: 5000.0
    damping_n_s_per_m: 50.0
