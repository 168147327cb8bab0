# AgileX Bunker Pro as simulated by the authors' Modelica model (docs/model.md).
# All numbers are in the authors' frames (world and chassis y up, chassis z to the right); the spec
# loader converts them once to the project frame (bunker/conventions.py). Points of the track plane
# are 2-D (x forward, y up) relative to the side's attachment point A. Provenance per group: README.md.
frame: authors_y_up
variant: as_published
description: "reproduces the authors' simulation, including the 181.18 kg grouser double count and the inertia quirks"

chassis:
  mass_kg: 149.4571417177305                       # docs/model.md §3, .mo L8595
  com_m: [0.03535770079, 0.12598, 0.287]           # in C (authors), L8590-8617
  inertia_kgm2: [3.5830886292313235, 9.186678131949648, 8.291632242939853]   # Ixx, Iyy, Izz about CoM, axes || C (authors)
  track_gauge_m: 0.574                              # frame_b = C + (0, 0, 0.574): right attach point
  reference_point_m: [0.03407, 0.29023, 0.287]     # RP (IMU / Vicon point) in C (authors), docs/model.md §2 item 8

suspension:                                         # docs/model.md §4.1, points (x, y) relative to A, authors' track plane
  sprocket_arm_pivot: [-0.21488, 0.04227]
  sprocket_center: [-0.40042, -0.03115]
  idler_bracket_pivot: [0.22252, 0.01926]
  idler_1_center: [0.42566, 0.04764]
  idler_2_center: [0.32744, -0.07227]
  upper_wheel_center: [-0.03379, 0.15530]
  bogie_pivot: [0.0, 0.0]
  front_cart_pivot: [0.11355, -0.09018]
  rear_cart_pivot: [-0.11355, -0.09018]
  road_wheel_1_center: [0.06105, -0.10651]          # front cart, rear
  road_wheel_2_center: [0.16605, -0.10651]          # front cart, front
  road_wheel_3_center: [-0.16605, -0.10651]         # rear cart, rear
  road_wheel_4_center: [-0.06105, -0.10651]         # rear cart, front
  springs:                                          # docs/model.md §4.4: f = c (s - s0) + d ds/dt, tension positive
    sprocket_arm: {point_a: [-0.130845, 0.0753724], body_a: sprocket_arm, point_b: [-0.15062, -0.03249], body_b: chassis,
                   stiffness_N_m: 131389.9743, damping_Ns_m: 13138.99743, rest_length_m: 0.10}
    bogie: {point_a: [0.07501, 0.07623], body_a: front_arm, point_b: [-0.07501, 0.07623], body_b: rear_arm,
            stiffness_N_m: 131389.9743, damping_Ns_m: 13138.99743, rest_length_m: 0.15375}
    idler: {point_a: [0.17068, 0.08769], body_a: chassis, point_b: [0.30566, 0.08769], body_b: idler_bracket,
            stiffness_N_m: 131389.9743, damping_Ns_m: 13138.99743, rest_length_m: 0.134}
  cart_stops:                                       # docs/model.md §4.5, both carts
    limit_rad: 0.05235987755982988
    stiffness_Nm_rad: 1.0e+6
    damping_Nms_rad: 10.0
  massless_links:                                   # docs/model.md §15 / §14.9: decision of this project (README.md)
    mass_kg: 0.01
    inertia_kgm2: 1.0e-6

rolling_bodies:                                     # docs/model.md §4.2: solid cylinders, m = rho pi (d/2)^2 L
  sprocket:    {diameter_m: 0.16,  length_m: 0.105, density_kg_m3: 1399.4110125,        contact: sprocket}
  idler_1:     {diameter_m: 0.139, length_m: 0.15,  density_kg_m3: 722.8451943481186,   contact: idler}
  idler_2:     {diameter_m: 0.126, length_m: 0.15,  density_kg_m3: 794.5646258503402,   contact: idler}
  upper_wheel: {diameter_m: 0.08,  length_m: 0.15,  density_kg_m3: 1142.9184375,        contact: idler}
  road_wheel_1: {diameter_m: 0.069, length_m: 0.024, density_kg_m3: 2295.0850661626,    contact: road_wheel}
  road_wheel_2: {diameter_m: 0.069, length_m: 0.024, density_kg_m3: 2295.0850661626,    contact: road_wheel}
  road_wheel_3: {diameter_m: 0.069, length_m: 0.024, density_kg_m3: 2295.0850661626,    contact: road_wheel}
  road_wheel_4: {diameter_m: 0.069, length_m: 0.024, density_kg_m3: 2295.0850661626,    contact: road_wheel}
  inertia_convention: msl_quirk                     # msl_quirk: spin inertia = m(L^2+3r^2)/12 (docs/model.md §4.2); geometric: m r^2/2

drive:                                              # docs/model.md §4.6
  filter_cutoff_Hz: 50.0                            # MSL Speed(exact=false): first-order filter
  chain_stiffness_Nm_rad: 1.0e+5
  chain_damping_Nms_rad: 5.0
  chain_ratio: 1.0

track:                                              # docs/model.md §6
  n_elements: 80
  total_length_m: 2.2268                            # 0.0586 x 38
  thickness_m: 0.012
  width_m: 0.15
  mass_kg: 6.2517                                   # whole track; element mass = mass / n
  inertia_convention: whole_track_mass              # as implemented: element inertia with the whole-track mass (docs/model.md §6.1); geometric: element mass
  layout_file: track_layout_80.yaml                 # initial positions (docs/model.md §6.4), same table both sides
  bushing:                                          # docs/model.md §6.3
    stiffening_factor: 100.0
    E_rubber_Pa: 1.0e+7
    poisson_rubber: 0.5
    damping_ratio: 0.1                              # D = 0.1 K (translations, torsion, out-of-plane rotation)
    damping_ratio_bending: 0.01                     # D = 0.01 K for in-plane bending
  grousers:                                         # docs/model.md §6.2, §6.6
    count: 38
    pitch_m: 0.0586
    length_m: 0.0146
    height_m: 0.0125
    mass_kg: 0.03285
    split_mass: full_per_piece                      # as implemented: each piece of a split grouser carries the full mass (181.18 kg)

roller_contact:                                     # docs/model.md §7
  window_kappa_1_m: 1000.0
  E_rubber_Pa: 1.0e+7
  poisson_rubber: 0.5
  E_roller_Pa: 7.0e+10
  poisson_roller: 0.33
  normal_damping_ratio: 0.001                       # D_n = K_n / 1000, D_l = K_l / 1000
  types:
    sprocket:   {width_m: 0.105, contact_length_m: 0.105, tangential: viscous, tangential_damping_Ns_m: 7.0e+5}
    idler:      {width_m: 0.15,  contact_length_m: 0.048, tangential: friction}
    road_wheel: {width_m: 0.024, contact_length_m: 0.024, tangential: friction}
  friction: {mu_s: 0.4, mu_k: 0.3, v_e1_m_s: 0.01, v_e2_m_s: 0.1, k_v_s_m: 0.0}

terrain_contact:                                    # docs/model.md §8
  n_lateral: 2
  E_rubber_Pa: 1.0e+7
  rubber_damping_Pa_s_m: 1000.0
  rate_delay_s: 0.001
  shear_reset_rate_1_s: 1000.0
  direction_speed_floor_m_s: 0.01
  bulldozing_speed_ramp_m_s: 0.01
  step_sharpness_s_m: 1000.0
  rigid_threshold_m: 0.001
  shear_scheme: trapezoidal                         # integration of the shear displacement inside the residual (EXUDYN_NOTES §4)
  far_height_m: 0.25                                # quick rejection: S origin this far above the ground -> no point in contact (the points lie within 0.12 m of it; exact, no effect on results; project choice)
  jacobian_velocity_chord_m_s: 5.0e-3               # chord (not tangent) of the terrain block's velocity columns in the contact Jacobian: the shear direction is regularised below 1 cm/s and a chord keeps Newton from overshooting (iteration matrix only; project choice, measured)
