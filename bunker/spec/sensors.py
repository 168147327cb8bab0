"""Sensor models as data: ``params/sensors/{imu,gnss,mocap,encoders}.yaml`` -> :class:`SensorsSpec`.

Frames: offsets are in chassis axes (FLU: x forward, y left, z up; REP-103) from the reference point RP
(docs/model.md §12.1); the world frame is ENU (x east, y north, z up) about the GNSS origin
(docs/model.md §12.3). Every noise figure is a standard deviation or a density and must be >= 0; an
unknown key is an error naming the file and the valid keys (:class:`bunker.spec._reader.Section`).
"""

from __future__ import annotations

from dataclasses import dataclass

from bunker.spec._reader import Section, SpecError

SENSOR_FILES = ("imu", "gnss", "mocap", "encoders")
"""The sensor files of ``params/sensors/`` (and the first key of a ``sensors.<file>.<key>`` override)."""

MAX_RATE_HZ = 10_000.0
"""Largest sensor output rate accepted [Hz]."""


@dataclass(frozen=True)
class ImuSpec:
    """An integrating MEMS IMU (docs/model.md §12.3).

    Attributes:
        source: the file.
        rate_hz: output rate 1/T [Hz]; each output is the mean over its period T.
        mount_offset: IMU origin from RP, chassis axes [m] (3,); the IMU axes are the chassis axes.
        accel_noise_density: white noise of the specific force [m/s^2/sqrt(Hz)] (per output:
            density / sqrt(T)).
        accel_bias_random_walk: bias random walk [m/s^3/sqrt(Hz)] (per output period: * sqrt(T)).
        accel_bias: constant (turn-on) bias, IMU axes [m/s^2] (3,).
        gyro_noise_density: white noise of the angular rate [rad/s/sqrt(Hz)].
        gyro_bias_random_walk: bias random walk [rad/s^2/sqrt(Hz)].
        gyro_bias: constant bias, IMU axes [rad/s] (3,).
    """

    source: str
    rate_hz: float
    mount_offset: tuple[float, float, float]
    accel_noise_density: float
    accel_bias_random_walk: float
    accel_bias: tuple[float, float, float]
    gyro_noise_density: float
    gyro_bias_random_walk: float
    gyro_bias: tuple[float, float, float]


@dataclass(frozen=True)
class GnssSpec:
    """An RTK GNSS receiver (docs/model.md §12.3).

    Attributes:
        source: the file.
        rate_hz: epoch rate [Hz].
        antenna_offset: antenna phase centre from RP, chassis axes [m] (3,).
        origin_lat_deg, origin_lon_deg, origin_alt_m: the geodetic point (WGS84, ellipsoidal height) of
            the world origin; world x, y, z are its east, north, up axes.
        base_station: the RTK base station's world position [m] (3,) (the baseline length sets the ppm
            term).
        horizontal_std: 1-sigma horizontal error of a fixed solution, per axis [m].
        vertical_std: 1-sigma vertical error of a fixed solution [m].
        baseline_ppm: error growth with the baseline length, added to both [m per m of baseline, 1e-6 =
            1 ppm].
        float_horizontal_std, float_vertical_std: 1-sigma errors of a float solution [m].
        float_rate, no_fix_rate: rate at which float / no-fix episodes start while fixed [1/s].
        float_duration, no_fix_duration: mean length of such an episode [s] (exponential).
    """

    source: str
    rate_hz: float
    antenna_offset: tuple[float, float, float]
    origin_lat_deg: float
    origin_lon_deg: float
    origin_alt_m: float
    base_station: tuple[float, float, float]
    horizontal_std: float
    vertical_std: float
    baseline_ppm: float
    float_horizontal_std: float
    float_vertical_std: float
    float_rate: float
    float_duration: float
    no_fix_rate: float
    no_fix_duration: float


@dataclass(frozen=True)
class MocapSpec:
    """A motion-capture system (VICON-like) tracking a marker body on the chassis (docs/model.md §12.3).

    Attributes:
        source: the file.
        rate_hz: frame rate [Hz].
        body_offset: the tracked body's origin from RP, chassis axes [m] (3,) (its axes are the chassis').
        position_std: 1-sigma position noise per axis [m].
        attitude_std: 1-sigma noise of roll, pitch and yaw [rad].
        occlusion_rate: rate at which occlusion gaps start while the body is seen [1/s].
        occlusion_duration: mean length of a gap [s] (exponential).
    """

    source: str
    rate_hz: float
    body_offset: tuple[float, float, float]
    position_std: float
    attitude_std: float
    occlusion_rate: float
    occlusion_duration: float


@dataclass(frozen=True)
class EncoderSpec:
    """Sprocket speeds as the robot's status message reports them (docs/model.md §12.3).

    Attributes:
        source: the file.
        rate_hz: status message rate [Hz].
        speed_std: 1-sigma noise of each sprocket speed [rad/s].
        resolution: quantisation step of the reported sprocket speed [rad/s] (0: none).
        motor_gear_ratio: motor revolutions per sprocket revolution, or None (then no motor rpm channels).
        motor_rpm_resolution: quantisation step of the reported motor speed [rpm] (0: none).
    """

    source: str
    rate_hz: float
    speed_std: float
    resolution: float
    motor_gear_ratio: float | None
    motor_rpm_resolution: float


@dataclass(frozen=True)
class SensorsSpec:
    """The sensor suite of a setup (``params/sensors/*.yaml``).

    Attributes:
        imu, gnss, mocap, encoders: the four sensors.
    """

    imu: ImuSpec
    gnss: GnssSpec
    mocap: MocapSpec
    encoders: EncoderSpec

    @property
    def rates_hz(self) -> dict[str, float]:
        """Output rate of every sensor [Hz]."""
        return {name: getattr(self, name).rate_hz for name in SENSOR_FILES}


def _rate(s: Section) -> float:
    return s.float("rate_hz", positive=True, max=MAX_RATE_HZ)


def _std(s: Section, key: str, max: float = 1.0e3) -> float:
    """A standard deviation, density or rate: a finite number >= 0."""
    return s.float(key, min=0.0, max=max)


def _offset(s: Section, key: str) -> tuple[float, float, float]:
    v = s.vector(key, 3)
    if any(abs(x) > 10.0 for x in v):
        raise SpecError(f"{s.source}: {s._name(key)} = {list(v)} is more than 10 m from RP")
    return v  # type: ignore[return-value]


def _duration(s: Section, key: str) -> float:
    return s.float(key, positive=True, max=1.0e6)


def build_imu(data: dict, source: str) -> ImuSpec:
    s = Section(data, source)
    acc = s.section("accelerometer")
    gyr = s.section("gyroscope")
    spec = ImuSpec(
        source=source,
        rate_hz=_rate(s),
        mount_offset=_offset(s, "mount_offset_m"),
        accel_noise_density=_std(acc, "noise_density_m_s2_per_sqrt_hz"),
        accel_bias_random_walk=_std(acc, "bias_random_walk_m_s3_per_sqrt_hz"),
        accel_bias=acc.vector("constant_bias_m_s2", 3),  # type: ignore[arg-type]
        gyro_noise_density=_std(gyr, "noise_density_rad_s_per_sqrt_hz"),
        gyro_bias_random_walk=_std(gyr, "bias_random_walk_rad_s2_per_sqrt_hz"),
        gyro_bias=gyr.vector("constant_bias_rad_s", 3),  # type: ignore[arg-type]
    )
    for sec in (acc, gyr, s):
        sec.done()
    return spec


def build_gnss(data: dict, source: str) -> GnssSpec:
    s = Section(data, source)
    org = s.section("origin")
    fix = s.section("fixed")
    flo = s.section("float")
    nof = s.section("no_fix")
    spec = GnssSpec(
        source=source,
        rate_hz=_rate(s),
        antenna_offset=_offset(s, "antenna_offset_m"),
        origin_lat_deg=org.float("latitude_deg", min=-90.0, max=90.0),
        origin_lon_deg=org.float("longitude_deg", min=-180.0, max=180.0),
        origin_alt_m=org.float("altitude_m", min=-1.0e3, max=1.0e4),
        base_station=s.vector("base_station_m", 3),  # type: ignore[arg-type]
        horizontal_std=_std(fix, "horizontal_std_m"),
        vertical_std=_std(fix, "vertical_std_m"),
        baseline_ppm=_std(fix, "baseline_ppm", max=1.0e6) * 1e-6,
        float_horizontal_std=_std(flo, "horizontal_std_m"),
        float_vertical_std=_std(flo, "vertical_std_m"),
        float_rate=_std(flo, "rate_per_s"),
        float_duration=_duration(flo, "mean_duration_s"),
        no_fix_rate=_std(nof, "rate_per_s"),
        no_fix_duration=_duration(nof, "mean_duration_s"),
    )
    for sec in (org, fix, flo, nof, s):
        sec.done()
    return spec


def build_mocap(data: dict, source: str) -> MocapSpec:
    s = Section(data, source)
    occ = s.section("occlusion")
    spec = MocapSpec(
        source=source,
        rate_hz=_rate(s),
        body_offset=_offset(s, "body_offset_m"),
        position_std=_std(s, "position_std_m"),
        attitude_std=_std(s, "attitude_std_rad", max=3.2),
        occlusion_rate=_std(occ, "rate_per_s"),
        occlusion_duration=_duration(occ, "mean_duration_s"),
    )
    occ.done()
    s.done()
    return spec


def build_encoders(data: dict, source: str) -> EncoderSpec:
    s = Section(data, source)
    ratio = s.raw("motor_gear_ratio", None)
    if ratio is not None:
        ratio = s.float("motor_gear_ratio", positive=True, max=1.0e4)
    spec = EncoderSpec(
        source=source,
        rate_hz=_rate(s),
        speed_std=_std(s, "speed_std_rad_s"),
        resolution=_std(s, "resolution_rad_s"),
        motor_gear_ratio=ratio,
        motor_rpm_resolution=_std(s, "motor_rpm_resolution", max=1.0e4),
    )
    s.done()
    return spec


BUILDERS = {"imu": build_imu, "gnss": build_gnss, "mocap": build_mocap, "encoders": build_encoders}
"""File name -> builder of its spec."""
