# Static-sinkage rig (bunker/sim/rigs.py: run_sinkage; `bunker rig sinkage`). Project frame (z up), SI units.
# The vehicle at rest (sprockets held at zero speed) drops from initial_clearance_m, sinks and settles
# for settle_s; sinkage and pressure are averaged over window_s. Soil damping k_v gives a settling time
# constant of ~0.25 s on sandy loam (k_v / (dp/dz) at the static sinkage), so 1.2 s is settled to < 1 %.
rig: sinkage
base_experiment: fig21
terrain: sandy_loam
start_xy_m: [0.0, 0.0]
yaw_rad: 0.0
initial_clearance_m: 0.0015
settle_s: 1.2
window_s: 0.3
max_relief_m: 0.001
