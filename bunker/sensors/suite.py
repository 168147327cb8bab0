"""The sensor suite of a run or a plant: IMU, GNSS, motion capture, encoders, each with its own stream.

Every noise draw comes from generators spawned from one seed (:class:`numpy.random.SeedSequence`): one
stream per sensor and purpose, each drawing a fixed number of values per reading, so the readings depend
on the seed and the truth only, not on how the time is cut into calls (:class:`SensorSuite`).
"""

from __future__ import annotations

import numpy as np

from bunker.sensors.encoders import Encoders
from bunker.sensors.gnss import Gnss
from bunker.sensors.imu import Imu
from bunker.sensors.mocap import Mocap
from bunker.sensors.readings import Readings
from bunker.sensors.truth import TruthSamples
from bunker.spec.sensors import SENSOR_FILES, SensorsSpec

SENSORS = SENSOR_FILES
"""The sensors of a suite, in reading order (the keys of :meth:`SensorSuite.read`)."""


def active_sensors(names) -> tuple[str, ...]:
    """The sensors named (None: all), in reading order.

    Raises:
        ValueError: an unknown sensor name.
    """
    names = SENSORS if names is None else (names,) if isinstance(names, str) else tuple(names)
    unknown = sorted(set(names) - set(SENSORS))
    if unknown:
        raise ValueError(f"sensors {unknown} unknown; valid: {', '.join(SENSORS)}")
    return tuple(name for name in SENSORS if name in names)


class SensorSuite:
    """The four sensors of a setup, read interval by interval.

    Args:
        spec: the sensor models (``setup.sensors``).
        seed: the seed every stream is spawned from.
        noise: False: ideal sensors (the noise-free truth at the sensors' instants and mount points, no
            biases, no outages; no draws).
        active: the sensors read (names of :data:`SENSORS`; None: all). The others return empty
            readings and draw nothing; each sensor has its own streams, so the active sensors' readings
            are the same whichever others are read.

    Raises:
        ValueError: an unknown sensor name in ``active``.
    """

    def __init__(
        self, spec: SensorsSpec, seed: int = 0, noise: bool = True, active: tuple[str, ...] | None = None
    ):
        self.spec, self.seed, self.noise = spec, seed, noise
        self.active = active_sensors(active)
        imu_ss, gnss_ss, mocap_ss, enc_ss = np.random.SeedSequence(seed).spawn(4)
        g_state, g_noise = (np.random.default_rng(s) for s in gnss_ss.spawn(2))
        m_state, m_noise = (np.random.default_rng(s) for s in mocap_ss.spawn(2))
        self.imu = Imu(spec.imu, np.random.default_rng(imu_ss), noise)
        self.gnss = Gnss(spec.gnss, g_state, g_noise, noise)
        self.mocap = Mocap(spec.mocap, m_state, m_noise, noise)
        self.encoders = Encoders(spec.encoders, np.random.default_rng(enc_ss), noise)
        self.t = 0.0

    @property
    def longest_period(self) -> float:
        """The longest look-back of a reading into the past [s] (the IMU's averaging period)."""
        return self.imu.period

    def channels(self, name: str) -> tuple[str, ...]:
        """The channels of one sensor."""
        return getattr(self, name).channels

    def empty(self) -> dict[str, Readings]:
        """No reading of any sensor (each with its channels)."""
        return {name: Readings.empty(self.channels(name)) for name in SENSORS}

    def read(self, samples: TruthSamples, t1: float) -> dict[str, Readings]:
        """Every sensor's readings due in (last t1, t1] [s], in time order.

        Args:
            samples: the truth covering [t - the IMU period, t1] for the readings due (more is fine).
            t1: the end of the interval [s].

        Raises:
            ValueError: t1 before the end of the last call.
        """
        if t1 < self.t - 1e-12:
            raise ValueError(f"SensorSuite.read: t1 = {t1} s is before the last interval's end {self.t} s")
        self.t = t1
        out = self.empty()
        out.update({name: getattr(self, name).read(samples, t1) for name in self.active})
        return out


def readings_for_run(
    setup, samples: TruthSamples, *, seed: int = 0, noise: bool = True, t_end: float | None = None
) -> dict[str, Readings]:
    """Every sensor's readings of a finished run: those a plant stepping the same run would give.

    The readings due in (0, t_end] (a plant's ``reset`` returns no readings at t = 0), with the streams
    of ``seed`` as :class:`bunker.plant.Plant` ``(setup, model, seed=seed, noise=noise)`` draws them.
    The ROS 2 bag writer uses it.

    Args:
        setup: the run's setup (its ``sensors``; loaded from ``params/sensors`` when None).
        samples: the run's truth samples (``Result.samples`` of :func:`bunker.sim.run.run`).
        seed: the seed of the sensor streams.
        noise: False: ideal sensors.
        t_end: the last time to read [s] (default: the last sample's).

    Returns:
        sensor name (:data:`SENSORS`) -> its :class:`Readings`.

    Raises:
        ValueError: no samples, or samples coarser than the suite's truth sample interval.
    """
    from bunker.sensors.truth import sample_interval

    spec = setup.sensors
    if spec is None:
        from bunker.spec import load_sensors

        spec = load_sensors(setup.layers or None)[0]
    if samples.t.shape[0] == 0:
        raise ValueError("readings_for_run: the run has no samples")
    need = sample_interval(setup.experiment.output_interval, spec)
    if samples.interval > need * (1 + 1e-9):
        raise ValueError(
            f"readings_for_run: the run recorded its truth every {samples.interval} s, its sensors need "
            f"{need} s ({', '.join(f'{k} {v:g} Hz' for k, v in spec.rates_hz.items())}): run it with "
            "these sensors (setup.sensors) loaded"
        )
    suite = SensorSuite(spec, seed, noise)
    return suite.read(samples, float(samples.t[-1]) if t_end is None else float(t_end))
