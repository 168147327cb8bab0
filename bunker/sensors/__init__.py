"""Sensor models (docs/model.md §12.3): what an IMU, an RTK GNSS receiver, a motion-capture system and
the sprocket encoders read of a simulated run, with noise from seeded streams.

Parameters: ``params/sensors/{imu,gnss,mocap,encoders}.yaml`` (:mod:`bunker.spec.sensors`, in a setup as
``setup.sensors``; ``--set sensors.imu.rate_hz=200``). The plant (:class:`bunker.plant.Plant`) fills its
observations' readings from a :class:`SensorSuite`; :func:`readings_for_run` gives the same readings for a
finished batch run::

    from bunker.sensors import readings_for_run
    from bunker.sim.run import run
    from bunker.spec import load_setup

    setup = load_setup("fig15")
    res = run(setup, stop_time=2.0)
    r = readings_for_run(setup, res.samples, seed=1)
    r["imu"].t, r["imu"].column("imu_az")          # 100 Hz, the mean over each 10 ms

Channels (units): ``imu`` (:data:`bunker.sensors.imu.CHANNELS`), ``gnss``
(:data:`bunker.sensors.gnss.CHANNELS`), ``mocap`` (:data:`bunker.sensors.mocap.CHANNELS`), ``encoders``
(:data:`bunker.sensors.encoders.CHANNELS`, plus motor rpm with a gear ratio).
"""

from bunker.sensors.imu import imu_columns, imu_mean
from bunker.sensors.readings import Readings
from bunker.sensors.suite import SENSORS, SensorSuite, readings_for_run
from bunker.sensors.truth import TruthSamples, TruthState, sample_interval, state_at

__all__ = [
    "SENSORS",
    "Readings",
    "SensorSuite",
    "TruthSamples",
    "TruthState",
    "imu_columns",
    "imu_mean",
    "readings_for_run",
    "sample_interval",
    "state_at",
]
