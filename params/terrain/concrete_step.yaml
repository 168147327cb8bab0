# Step of Fig 21 (docs/model.md §9.1, §9.3): Surface_with_step, 8 x 8 m area at (-4, -4),
# elevation 0.153 (tanh(1e4 (x - 0.3)) + 1) / 2 inside the area, 0 outside; concrete inside.
frame: project_z_up
description: "concrete with a 0.153 m step at x = 0.3 m (tanh edge)"
surface: {kind: step, height_m: 0.153, x_m: 0.3, sharpness_1_m: 1.0e+4}
area: {x_m: [-4.0, 4.0], y_m: [-4.0, 4.0]}
soil_inside: concrete
soil_outside: rigid_default
