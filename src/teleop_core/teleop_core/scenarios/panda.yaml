# Franka Emika Panda on both sides (the example-robot-data URDF; the fingers locked at 0), the
# paper's law, gains and delays; the operator pushes the master's tip in 3-D. SI units.
name: panda
description: Panda on both sides, the proposed law and the paper's delays, a 3-D operator force
duration_s: 20.0
plant_dt_s: 0.001
control_period_s: 0.001
plant:
  engine: pinocchio
master:
  model: urdf
  urdf: panda                       # example-robot-data: panda_description/urdf/panda.urdf
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7]
  tip_frame: panda_hand_tcp
  viscous_friction: [0.5]           # [N m s/rad] every joint
  coulomb_friction: [0.2]           # [N m]
  q0_rad: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # the Panda's ready pose
  qd0_rad_s: [0, 0, 0, 0, 0, 0, 0]
  torque_limit_nm: []               # the URDF's effort limits: 87 N m (1-4), 12 N m (5-7)
slave:
  model: urdf
  urdf: panda
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7]
  tip_frame: panda_hand_tcp
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [0.3, -0.6, 0.2, -2.1, 0.1, 1.7, 0.6]
  qd0_rad_s: [0, 0, 0, 0, 0, 0, 0]
  torque_limit_nm: []
controller:
  name: proposed
  case3:
    membership_count: 1     # 2n = 14 inputs: the rule grid is count^14 (see docs/robots.md)
operator:                           # F_h = f_h(t) + b_h Xdot_m + k_h (X_m - x_m0), base frame
  stiffness_n_per_m: 10.0
  damping_n_s_per_m: 2.0
  rest_point_m: [0.307, 0.0, 0.487]   # the master's tip in the ready pose
  force:
    amplitude_n: [2.0, 2.0, -2.0]     # pushes the tip forward, left and down, 2 s .. 8 s
environment:                        # F_e = b_e Xdot_s + k_e (X_s - x_s0)
  stiffness_n_per_m: 10.0
  damping_n_s_per_m: 2.5
  rest_point_m: [0.307, 0.0, 0.487]
