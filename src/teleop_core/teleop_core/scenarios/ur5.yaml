# Universal Robots UR5 on both sides (the example-robot-data URDF), the paper's law, gains and
# delays; the operator pushes the master's tool flange in 3-D. SI units.
name: ur5
description: UR5 on both sides, the proposed law and the paper's delays, a 3-D operator force
duration_s: 20.0
plant_dt_s: 0.001
control_period_s: 0.001
plant:
  engine: pinocchio
master:
  model: urdf
  urdf: ur5                         # example-robot-data: ur_description/urdf/ur5_robot.urdf
  joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
           wrist_3_joint]
  tip_frame: tool0
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qd0_rad_s: [0, 0, 0, 0, 0, 0]
  torque_limit_nm: []               # the URDF's: 150 N m (shoulder, elbow), 28 N m (wrists)
slave:
  model: urdf
  urdf: ur5
  joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
           wrist_3_joint]
  tip_frame: tool0
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [0.3, -1.3, 1.3, -1.4, -1.5, 0.2]
  qd0_rad_s: [0, 0, 0, 0, 0, 0]
  torque_limit_nm: []
controller:
  name: proposed
  case3:
    membership_count: 1     # 2n = 12 inputs: the rule grid is count^12 (see docs/robots.md)
operator:
  stiffness_n_per_m: 10.0
  damping_n_s_per_m: 2.0
  rest_point_m: [0.487, 0.109, 0.432]   # the master's flange in its initial pose
  force:
    amplitude_n: [2.0, 2.0, -2.0]
environment:
  stiffness_n_per_m: 10.0
  damping_n_s_per_m: 2.5
  rest_point_m: [0.487, 0.109, 0.432]
