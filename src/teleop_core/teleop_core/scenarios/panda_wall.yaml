# The slave Panda driven into a wall and released (MuJoCo contact). Both sides Panda, Nuno's
# P+d with gravity compensation (the arms hold their pose, so the contact is the only thing
# that stops the slave); the operator pushes the master's tip forward (+x) from 2 s to 8 s,
# the slave follows and meets a wall 4 cm ahead of its tip; after 8 s the operator lets go.
# The contact force MuJoCo computes is the slave's environment force (wrench topic, metrics,
# bag). SI units.
name: panda_wall
description: Panda on both sides, the slave driven into a MuJoCo wall and released
duration_s: 12.0
plant_dt_s: 0.001
control_period_s: 0.001
plant:
  engine: mujoco
  mujoco:
    integrator: implicitfast
    tip_radius_m: 0.01              # the sphere at the slave's tip that touches the wall
master: &panda
  model: urdf
  urdf: panda
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7]
  tip_frame: panda_hand_tcp
  viscous_friction: [0.5]
  coulomb_friction: [0.2]
  q0_rad: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  qd0_rad_s: [0, 0, 0, 0, 0, 0, 0]
  torque_limit_nm: []
slave: *panda
controller:
  name: nuno
  case3:
    membership_count: 1     # 2n = 14 inputs: the rule grid is count^14 (see docs/robots.md)
operator:                 # F_h: the force the master's tip exerts on the operator
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 5.0
  rest_point_m: [0.307, 0.0, 0.487]
  force:
    amplitude_n: [-15.0, 0.0, 0.0]  # the operator pushes the tip towards +x with 15 N
    t_rise_start_s: 2.0
    t_rise_end_s: 3.0
    t_fall_start_s: 7.0
    t_fall_end_s: 8.0
environment:              # no spring: the wall is the environment
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 0.0
  rest_point_m: [0.307, 0.0, 0.487]
  wall:
    enabled: true
    point_m: [0.347, 0.0, 0.0]      # 4 cm ahead of the slave's tip in the ready pose
    normal: [-1.0, 0.0, 0.0]        # facing the arm
    stiffness_n_per_m: 5000.0
    damping_n_s_per_m: 50.0
