# The paper's arms and delays, the slave's environment a stiff wall: a unilateral
# spring-damper at the plane x = 0.5 m (the built-in model). Nuno's P+d with gravity
# compensation; the operator drives the master's end point forwards (+x) from 2 s, the slave
# follows into the wall and pushes; from 7 s to 11 s the operator slowly lets go (the unloading
# over which the perceived stiffness is measured). SI units.
name: wall
description: the paper's arms, the slave driven into a stiff wall (x = 0.5 m) and released
duration_s: 13.0
controller:
  name: nuno
operator:                 # F_h: the force the master's end point exerts on the operator
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 5.0
  rest_point_m: [0.707, 1.707]
  force:
    amplitude_n: [-10.0, 0.0]   # the operator pushes the end point towards +x with 10 N
    t_rise_start_s: 2.0
    t_rise_end_s: 3.0
    t_fall_start_s: 7.0
    t_fall_end_s: 11.0
environment:              # no spring: the wall is the environment
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 0.0
  rest_point_m: [0.5, 0.866]
  wall:
    enabled: true
    point_m: [0.5, 0.0]
    normal: [-1.0, 0.0]     # facing the arm (the slave's end point starts at x = 0.24 m)
    stiffness_n_per_m: 2000.0
    damping_n_s_per_m: 20.0
