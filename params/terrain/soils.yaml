# Soil parameter sets, keys and units exactly as the authors' code uses them (docs/model.md §9.2, §13.1-2).
#   mu: friction cap mu_s [-]; kc [N/m^(n+1)]; kphi [N/m^(n+2)]; kv: soil damping [Pa s/m]; n [-];
#   c: cohesion [Pa]; phi_deg: internal friction angle [deg]; K: shear modulus (Janosi) [m];
#   gamma_s: soil weight density [N/m^3].
#   law (optional): the soil law of the normal pressure (bunker/forces/soil_laws): bekker_rubber (default, the
#   authors' Bekker sinkage in series with the track rubber) or bekker_rigid (Bekker sinkage, no rubber).
rigid_default:            # Surface_base built-in defaults ("rigid"); linoleum (Fig 15/16) and outside every area
  mu: 0.7
  kc: 0.0
  kphi: 1.0e+10
  kv: 1.0e+5
  n: 1.0
  c: 2.2539e+6
  phi_deg: 44.5
  K: 0.0002
  gamma_s: 14126.4
sandy_loam: &sandy_loam   # Fig 18/20 (Wong's sandy loam; the paper's Table 1 prints kN-based values)
  mu: 0.9
  kc: 52530.0
  kphi: 1127970.0
  kv: 530100.0
  n: 0.9
  c: 0.0
  phi_deg: 20.0
  K: 0.025
  gamma_s: 11000.0
concrete:                 # Fig 21: the defaults except mu
  mu: 0.9
  kc: 0.0
  kphi: 1.0e+10
  kv: 1.0e+5
  n: 1.0
  c: 2.2539e+6
  phi_deg: 44.5
  K: 0.0002
  gamma_s: 14126.4
lete_sand:                # a firmer soil for the multi-soil example terrains (bumpy_field); not used by the paper.
  # n, kc, kphi, c, phi, K: LETE sand of Wong, "Theory of Ground Vehicles" (2008), Table 2.3, as commonly
  # transcribed (n 0.79, kc 102 kN/m^(n+1), kphi 5301 kN/m^(n+2), c 1.3 kPa, phi 31.1 deg, K 1.2 cm); not
  # re-checked against the book. mu, kv: sandy loam's (assumed); gamma_s: 1.6 t/m^3 dry sand (assumed).
  mu: 0.9
  kc: 102000.0
  kphi: 5301000.0
  kv: 530100.0
  n: 0.79
  c: 1300.0
  phi_deg: 31.1
  K: 0.012
  gamma_s: 15700.0
sandy_loam_rigid_track:   # sandy loam under the bekker_rigid law (no rubber in series): the law registry's example; not used by the paper
  <<: *sandy_loam         # every parameter of sandy_loam (YAML merge key) ...
  law: bekker_rigid       # ... with the other soil law
