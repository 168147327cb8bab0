# Steady-turning rig (bunker/sim/rigs.py: run_turning; `bunker rig turning`). Project frame (z up), SI units.
# After settle_s at rest both sprockets ramp (ramp_s) to fixed speeds; yaw rate, speed and side slip are
# averaged over window_s after transient_s. Default speeds: the fig15 steady window (docs/model.md §10.1,
# right 9.8776, left 1.6988 rad/s); fig18's pivot turn is right 4.0402, left -3.9902 rad/s.
rig: turning
base_experiment: fig21
terrain: linoleum
start_xy_m: [0.0, 0.0]
yaw_rad: 0.0
initial_clearance_m: 0.0015
settle_s: 1.0
ramp_s: 0.3
transient_s: 0.7
window_s: 2.0
sprocket_speeds_rad_s: [9.8776, 1.6988]   # right, left [rad/s], positive forward
