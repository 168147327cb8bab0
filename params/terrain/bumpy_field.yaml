# Example grid terrain for rigs and tests (not a paper experiment): 6 x 4 m of 1 m faces with bumps of a few
# centimetres, bicubic Hermite patches with zero twist (docs/model.md §9.1); slopes by central differences (no
# slopes_x/slopes_y given). Sandy loam and LETE sand per face; the rigid default (z = 0) outside the area.
# heights_m: nv = 5 rows (row j at y_j = -2 + j m, first row at y_min) of nu = 7 values (x_i = -1 + i m).
# soil_faces: nv - 1 = 4 rows (faces y_j <= y < y_j+1) of nu - 1 = 6 names (faces x_i < x <= x_i+1).
frame: project_z_up
description: "6 x 4 m bumpy grid (+-5 cm), sandy loam and LETE sand per face, rigid default outside"
area: {x_m: [-1.0, 5.0], y_m: [-2.0, 2.0], nu: 7, nv: 5}
surface:
  kind: grid
  heights_m:
    - [0.0,  0.0,   0.0,  0.0,   0.0,   0.0,  0.0]
    - [0.0,  0.03, -0.02, 0.04,  0.01, -0.03, 0.0]
    - [0.0, -0.02,  0.05, 0.0,  -0.04,  0.02, 0.0]
    - [0.0,  0.04,  0.01, -0.03, 0.03,  0.0,  0.0]
    - [0.0,  0.0,   0.0,  0.0,   0.0,   0.0,  0.0]
soil_faces:
  - [sandy_loam, sandy_loam, sandy_loam, lete_sand,  lete_sand,  lete_sand]
  - [sandy_loam, sandy_loam, lete_sand,  lete_sand,  lete_sand,  sandy_loam]
  - [sandy_loam, lete_sand,  lete_sand,  sandy_loam, sandy_loam, sandy_loam]
  - [lete_sand,  lete_sand,  sandy_loam, sandy_loam, sandy_loam, sandy_loam]
soil_outside: rigid_default
