# Raw inputs of the bunker pipeline: what each file is and its SHA-256.
# Read with bunker.data.load_measurement_manifest. Paths are relative to this directory.
# The data files themselves are NOT in git: they are fetched into raw_data/published/ from the
# authors' repository (URLs below) and checked against these checksums.
version: 1
description: >-
  Published data of Bascetta et al. (ROSETEA-lab/modelica_agilexbunker, commit 93c23ae, BSD-3-Clause):
  sprocket speeds recorded on the robot during the experiments of Figs 15, 16, 18, 20 and the chassis mesh.
  The measured VICON, RTK-GPS and IMU recordings of the paper are not published.
files:
  - file: published/Fig_15_speeds.mat
    sha256: d6798e2d485a4a39061310782d564bcb15a3d6bf2605893caa672ef750fd1a5f
    source: https://raw.githubusercontent.com/ROSETEA-lab/modelica_agilexbunker/93c23ae29d5a65ee51bed31dea3cb0adf4e6ee3b/Fig_15_speeds.mat
    rate_hz: 50
    clock: robot
    frame: "-"
    kind: sprocket_speeds
    experiment: fig15
    description: "MATLAB 5: row vectors t [s, ~50 Hz, non-uniform], speed0 (right sprocket), speed1 (left sprocket) [rad/s, positive forward]; indoor step steering"
  - file: published/Fig_16_speeds.mat
    sha256: b65909f9611cb610ae2dfa8c03cce22da3d036a94254a006ef7742b6db257db5
    source: https://raw.githubusercontent.com/ROSETEA-lab/modelica_agilexbunker/93c23ae29d5a65ee51bed31dea3cb0adf4e6ee3b/Fig_16_speeds.mat
    rate_hz: 50
    clock: robot
    frame: "-"
    kind: sprocket_speeds
    experiment: fig16
    description: "as Fig_15_speeds.mat; indoor ramp steering"
  - file: published/Fig_18_speeds.mat
    sha256: 0a0aace16cd9536cc33a90c3427d570dbc511854a1ac0762b01482f9160d03c5
    source: https://raw.githubusercontent.com/ROSETEA-lab/modelica_agilexbunker/93c23ae29d5a65ee51bed31dea3cb0adf4e6ee3b/Fig_18_speeds.mat
    rate_hz: 50
    clock: robot
    frame: "-"
    kind: sprocket_speeds
    experiment: fig18
    description: "as Fig_15_speeds.mat; outdoor pivot turn"
  - file: published/Fig_20_speeds.mat
    sha256: debcb98bb2a9d719a671f33207c77162863da34d7b04c756c2e84eac49d5c500
    source: https://raw.githubusercontent.com/ROSETEA-lab/modelica_agilexbunker/93c23ae29d5a65ee51bed31dea3cb0adf4e6ee3b/Fig_20_speeds.mat
    rate_hz: 50
    clock: robot
    frame: "-"
    kind: sprocket_speeds
    experiment: fig20
    description: "as Fig_15_speeds.mat; outdoor step steering"
  - file: published/chassis.stl
    sha256: 70d61ef7575f988c54744427a19103112d7a95021a849a9334c7ff9fca540add
    source: https://raw.githubusercontent.com/ROSETEA-lab/modelica_agilexbunker/93c23ae29d5a65ee51bed31dea3cb0adf4e6ee3b/chassis.stl
    rate_hz: null
    clock: null
    frame: chassis_authors_y_up
    kind: mesh
    description: "binary STL of the chassis for visualisation, millimetres, authors' chassis frame (y up)"
