# Example file-based grid terrain (not a paper experiment): a 0.1 m Gaussian mound (sigma 0.6 m) centred at
# (3, 0) m, vertex heights in hill.csv (nv = 9 rows along y of nu = 9 values along x, 0.5 m spacing);
# slopes by central differences. Sandy loam inside the 4 x 4 m area, the rigid default (z = 0) outside.
frame: project_z_up
description: "0.1 m mound of sandy loam from a CSV height grid"
area: {x_m: [1.0, 5.0], y_m: [-2.0, 2.0], nu: 9, nv: 9}
surface: {kind: grid, file: hill.csv}
soil_inside: sandy_loam
soil_outside: rigid_default
