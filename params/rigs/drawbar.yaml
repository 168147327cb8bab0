# Drawbar-pull rig (bunker/sim/rigs.py: run_drawbar; `bunker rig drawbar`). Project frame (z up), SI units.
# The vehicle, solver and sprocket-speed input form come from base_experiment (fig21 commands both
# sprockets in rad/s); the rig replaces its terrain, start pose, stop time and inputs. Per slip i one run:
#   settle_s at rest (1.5 mm drop, pre-stretched track relaxes; hitch x, y and yaw held),
#   ramp_s: both sprockets 0 -> sprocket_speed_rad_s and the hitch 0 -> v = (1 - i) omega r together,
#   transient_s: wait (>= one transit of the contact length at the track speed: ~0.7 m / 0.49 m/s = 1.4 s),
#   window_s: the pull is averaged (the element-passing ripple, omega r / l_e ~ 18 Hz, averages out).
rig: drawbar
base_experiment: fig21
terrain: sandy_loam                    # default of --terrain
start_xy_m: [-2.0, 0.0]                # RP start, world x, y [m]; the vehicle drives towards +x
yaw_rad: 0.0
initial_clearance_m: 0.0015            # lowest track point (grouser tip, or rubber without grousers) above ground at t = 0
settle_s: 1.0
ramp_s: 0.3
transient_s: 1.5
window_s: 1.0
sprocket_speed_rad_s: 5.72846083117084 # both sprockets, fig21's step (0.49 m/s track speed at r = 0.086 m)
slips: [0.02, 0.05, 0.1, 0.2, 0.3, 0.5]
hitch_height_m: 0.0                    # above the ground; at the vehicle CoM in x, y. 0: no load transfer (as Wong's formula)
max_relief_m: 0.001                    # the terrain under the swept path must be level to this [m]
