# The robot's firmware mapping of a commanded (V, omega) to sprocket speeds:
#   omega_R,L = (V +- omega B_k / 2) / r_k
# r_k and B_k were fitted to the published sprocket-speed recordings (Figs 15/16/18/20 steady windows,
# docs/model.md §10.1): they are effective values of the firmware, not the geometric sprocket radius
# (0.086 m at the element centre line) or the track gauge (0.574 m).
wheel_radius_m: 0.0866
track_base_m: 0.707
