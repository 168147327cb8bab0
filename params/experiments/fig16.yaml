# Fig 16: indoor ramp steering (V step 1 m/s, omega ramp 0 -> 1 rad/s) on linoleum. MODEL.md §11, .mo L8716-8720.
name: fig16
description: "indoor ramp steering, V = 1 m/s, omega ramp 0 -> 1 rad/s at 0.079 rad/s^2, linoleum"
vehicle: as_published
terrain: linoleum
solver: default
frame: authors_y_up
start_rp_m: [3.959935493675186, 0.45838, 3.7029394053215503]
yaw_rad: -0.023769468218072194
stop_time_s: 39.0
output_interval_s: 0.02
inputs:
  recorded: {file: Fig_16_speeds.mat}
  commanded:                          # V step at 3.2 s; omega ramps at 0.079 rad/s^2 from the V step until 1 rad/s
    V_m_s: [[0.0, 0.0], [3.2, 0.0], [3.2, 1.0], [39.0, 1.0]]
    omega_rad_s: [[0.0, 0.0], [3.2, 0.0], [15.858227848101266, 1.0], [39.0, 1.0]]
