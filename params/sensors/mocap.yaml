# Motion capture (VICON-like, docs/model.md §12.3): the pose of a marker body on the chassis. The paper's
# indoor system (paper sect. 3.1): 30 VICON cameras, 120 frames per second, "spatial resolution in the millimetre
# range"; sub-millimetre noise as VICON's own figures for a calibrated volume. Occluded frames are NaN rows.
rate_hz: 120.0                                      # paper, sect. 3.1
body_offset_m: [0.0, 0.0, 0.0]                      # from RP, chassis axes (the paper tracks "the centre of mass")
position_std_m: 3.0e-4                              # sub-millimetre (VICON; assumed value)
attitude_std_rad: 5.0e-4                            # ~0.3 mm over the ~0.5 m marker spread (assumed)
occlusion:                                          # gaps in the tracking (rate 0: none)
  rate_per_s: 0.0
  mean_duration_s: 0.2
