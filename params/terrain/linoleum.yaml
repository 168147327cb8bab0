# Indoor floor of Figs 15/16 (docs/model.md §9.3): Surface_base, flat, DefaultCharSurface = true.
# Area 14.8 x 7.3 m at the authors' offset (x, z) = (-2.5, -1.7); project frame y = -z_authors.
frame: project_z_up
description: "flat linoleum floor, the authors' rigid default soil everywhere"
surface: {kind: flat}
area: {x_m: [-2.5, 12.3], y_m: [-5.6, 1.7]}
soil_inside: rigid_default
soil_outside: rigid_default
