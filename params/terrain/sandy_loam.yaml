# Outdoor field of Figs 18/20 (docs/model.md §9.3): Surface_base, flat, one face of sandy loam,
# 14.8 x 7.2 m centred on the origin; the rigid default outside the area.
frame: project_z_up
description: "flat sandy loam field (one face), rigid default outside"
surface: {kind: flat}
area: {x_m: [-7.4, 7.4], y_m: [-3.6, 3.6]}
soil_inside: sandy_loam
soil_outside: rigid_default
