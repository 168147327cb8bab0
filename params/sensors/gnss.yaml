# RTK GNSS receiver (docs/model.md §12.3): the paper's outdoor receiver (paper sect. 3.2): 5 Hz, horizontal
# 7 mm + 1 ppm, vertical 14 mm + 1 ppm (taken as 1-sigma, per horizontal axis). Positions are the antenna's,
# converted from the world frame (ENU about `origin`) to WGS84 latitude, longitude, ellipsoidal height
# with pymap3d. Fix status as NMEA GGA quality: 4 RTK fixed, 5 RTK float, 0 no fix (position NaN).
rate_hz: 5.0                                        # paper, sect. 3.2
antenna_offset_m: [0.0, 0.0, 0.0]                   # from RP, chassis axes: the paper measures "the centre of mass"
origin:                                             # the world origin (assumed: a field near Milan; the paper gives none)
  latitude_deg: 45.4642
  longitude_deg: 9.19
  altitude_m: 120.0
base_station_m: [0.0, 0.0, 0.0]                     # RTK base in the world frame: the baseline of the ppm term
fixed:
  horizontal_std_m: 0.007                           # paper, sect. 3.2
  vertical_std_m: 0.014                             # paper, sect. 3.2
  baseline_ppm: 1.0                                 # paper, sect. 3.2
float:                                              # RTK float episodes (assumed figures; rate 0: never)
  horizontal_std_m: 0.2
  vertical_std_m: 0.4
  rate_per_s: 0.0
  mean_duration_s: 5.0
no_fix:                                             # no solution (rate 0: never)
  rate_per_s: 0.0
  mean_duration_s: 2.0
