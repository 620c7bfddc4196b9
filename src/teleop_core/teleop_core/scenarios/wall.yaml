# The paper's arms and delays, the slave's environment a stiff wall: a unilateral
# spring-damper at the plane x = 0.85 m (the built-in model). Nuno's P+d with gravity
# compensation. The operator is a stiff hand (300 N/m, 5 N s/m) holding the master's end
# point (x = 0.707 m at q0; the slave starts where the master does, as a session in contact
# would, so that even a law that drifts reaches the wall); from
# 2 s to 3 s the hand's set point moves 0.25 m forwards (+x), the slave follows into the wall
# and pushes; from 7 s to 11 s the hand slowly lets go (the unloading over which the
# perceived stiffness is measured) and the arms have 4 s to settle (a sustained oscillation
# in the last 3 s is a limit cycle: metrics.oscillation_*). SI units.
name: wall
description: the paper's arms, the slave driven into a stiff wall (x = 0.85 m) by a stiff hand and released
duration_s: 15.0
controller:
  name: nuno
slave:
  q0_rad: [0.7853981633974483, 0.7853981633974483]   # [pi/4, pi/4], the master's
operator:                 # F_h: the force the master's end point exerts on the operator
  stiffness_n_per_m: 300.0
  damping_n_s_per_m: 5.0
  rest_point_m: [0.707, 1.707]    # the master's end point at q0
  set_point_travel_m: [0.25, 0.0] # the hand's set point moves 0.25 m towards +x and back
  force:
    amplitude_n: [0.0, 0.0]       # no exogenous force besides the hand's spring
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
    point_m: [0.85, 0.0]
    normal: [-1.0, 0.0]     # facing the arm (the slave's end point starts at x = 0.707 m)
    stiffness_n_per_m: 2000.0
    damping_n_s_per_m: 20.0
