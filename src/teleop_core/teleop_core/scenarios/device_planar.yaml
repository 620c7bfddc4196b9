# A planar 2-axis device at the master moves the paper's planar slave arm (Table 1) in the
# arm's plane: the device's 20 x 15 cm workspace, scaled by 5, covers the arm's reach near its
# initial tip; the hand traces a Lissajous curve. Task-space P+d (ts_pd) over the paper's
# delays. SI units.
name: device_planar
description: a planar device at the master, the paper's planar slave arm, task-space P+d
duration_s: 20.0
plant_dt_s: 0.001
control_period_s: 0.001
master:
  model: device
  device: planar2                   # docs/devices.md: box 200 x 150 mm
  q0_rad: [0.0, 0.0]                # [m] the handle at the workspace's centre
  qd0_rad_s: [0.0, 0.0]             # [m/s]
slave:                              # Table 1's slave
  model: planar
  masses_kg: [3.4, 0.25]
  lengths_m: [1.0, 1.0]
  q0_rad: [1.0471975511965976, 0.7853981633974483]   # [pi/3, pi/4]
  qd0_rad_s: [0.0, 0.0]
controller:
  name: ts_pd
mapping:
  position_scale: 5.0               # 1 cm at the device: 5 cm at the arm's tip
  offset_m: []                      # the device's centre on the arm's initial tip
  force_scale: 1.0
operator:
  stiffness_n_per_m: 200.0
  damping_n_s_per_m: 5.0
  rest_point_m: [0.0, 0.0]
  force:
    amplitude_n: [0.0, 0.0]
  path:
    amplitude_m: [0.04, 0.03]
    frequency_hz: [0.1, 0.15]
    phase_rad: [0.0, 1.571]
    start_s: 1.0
environment:                        # free motion
  stiffness_n_per_m: 0.0
  damping_n_s_per_m: 0.0
  rest_point_m: [0.5, 0.866]
