# Tiny end-to-end configuration of the workflow tests (tests/workflow/test_workflow.py): two short runs,
# one variant, one two-run sweep. The tests replace data.published_dir by $BUNKER_DATA_DIR (default
# ../shared/raw_data/published beside the repository) and data.measured_dir by their own directory.
experiments: [fig15, fig21]
variants: [as_published]
stop_time: 0.3
input: auto
data:
  published_dir: ../shared/raw_data/published
  download: false
  measured_dir: measured
reduced:
  experiments: [fig15]
outputs:
  rrd: true
  figures: true
sweeps:
  - name: bushing
    experiment: fig21
    variant: as_published
    stop_time: 0.2
    rows:
      - {vehicle.track.bushing.stiffening_factor: 50}
      - {vehicle.track.bushing.stiffening_factor: 100}
    outputs: [final_pitch, mean_speed, absmax_imu_ax]
