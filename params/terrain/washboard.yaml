# Example analytic terrain (not a paper experiment): corrugations across x, z = 0.02 sin(2 pi x / 0.5 m),
# inside a 10 x 4 m area of concrete (z = 0 and the rigid default outside; the corrugation is 0 at both
# x ends of the area, so the surface is continuous there).
frame: project_z_up
description: "concrete washboard, 2 cm amplitude, 0.5 m wavelength along x"
area: {x_m: [0.0, 10.0], y_m: [-2.0, 2.0]}
surface: {kind: sinusoid, amplitude_x_m: 0.02, wavelength_x_m: 0.5, extent: area}
soil_inside: concrete
soil_outside: rigid_default
