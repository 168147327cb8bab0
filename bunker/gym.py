"""The plant as a Gymnasium environment (issue 12, item 6): the optional extra ``pip install -e '.[gym]'``.

::

    import gymnasium as gym
    import bunker.gym  # registers "bunker/Bunker-v0" (or gym.make("bunker.gym:bunker/Bunker-v0"))

    env = gym.make("bunker/Bunker-v0", experiment="fig20", model="reduced", dt=0.1, horizon=30.0)
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break

Only the wrapper: the environment has no task, so its reward is 0 unless a ``reward`` function is
given. A documented example (not part of the environment), holding 0.5 m/s straight ahead::

    def hold_speed(truth, command):
        '''truth: the plant's ground truth (signals.csv names); command: (v [m/s], omega [rad/s]).'''
        return -abs(truth["v_forward"] - 0.5) - 0.1 * abs(truth["yaw_rate"])

    env = gym.make("bunker/Bunker-v0", reward=hold_speed)

**Action**: Box [-1, 1]^2 (float32), the commanded (v / v_max, omega / omega_max), clipped to the box,
mapped to sprocket speeds by the firmware map omega_R,L = (v +- omega B / 2) / r
(``params/firmware.yaml``) and held over one control period ``dt``. The defaults split the plant's
sprocket limit (:data:`bunker.plant.MAX_SPROCKET_SPEED`, belt speed limit v_lim = that times r) evenly:
v_max = v_lim / 2, omega_max = v_lim / B, so every action of the box is within the limit on both sides
(8.66 m/s, hence 4.33 m/s and 12.2 rad/s for the Bunker Pro's firmware map). Smaller ``v_max`` and
``omega_max`` make a gentler robot; larger ones that break the limit are refused.

**Observation**: Box (float64) of the ground-truth columns named in ``observation`` (default
:data:`DEFAULT_OBSERVATION`), in that order, SI units as in :mod:`bunker.columns`, with the bounds of
:func:`observation_bounds`: x and y within the terrain's area, ``yaw`` wrapped to [-pi, pi] (the
signals' yaw is unwrapped), angles within +-pi, speeds within twice the belt speed limit, yaw rate
within four times v_lim / B, slip ratios within +-2, sprocket speeds within twice the plant's limit.
The sensor readings (``obs.imu`` ... of :class:`bunker.plant.Observation`) are not in it yet.

**Episode**: ``reset`` puts the vehicle at the experiment's start pose at rest (t = 0); it is
*terminated* when the vehicle's footprint (RP +- :func:`bunker.sim.run.footprint_half_length`) leaves
the terrain's area, *truncated* at ``horizon`` seconds. ``info``: ``t`` [s], ``truth`` (every column
at the step's end), ``command`` (v, omega) of the step. A solver failure raises
:class:`bunker.sim.run.SimulationError` (then only ``reset`` is accepted). ``env.unwrapped.plant`` is
the :class:`bunker.plant.Plant` (``plant.signals()``: the episode's ground truth at the output interval).
Each ``reset`` makes a new plant: about 0.01 s for the reduced model once its belt path is cached, a
few seconds for the full model (built again). ``reset(seed=s)`` seeds the plant's generator (the
sensor models' noise) with ``s``; ``reset()`` without a seed draws the plant's seed from the
environment's ``np_random``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "bunker.gym needs Gymnasium, the optional 'gym' extra: pip install -e '.[gym]' "
        "(or pip install gymnasium)"
    ) from exc

from bunker.errors import ArgumentError
from bunker.plant import MAX_SPROCKET_SPEED, Plant
from bunker.sim.run import footprint_half_length
from bunker.spec import load_setup

ENV_ID = "bunker/Bunker-v0"
"""The registered id (``gymnasium.make(ENV_ID, **kwargs)``)."""

DEFAULT_OBSERVATION = ("x", "y", "yaw", "v_forward", "yaw_rate")
"""Default observation: RP's world position [m], heading [rad], forward speed [m/s], yaw rate [rad/s]."""

OBSERVABLE = (
    "x",
    "y",
    "yaw",
    "roll",
    "pitch",
    "v_forward",
    "speed",
    "yaw_rate",
    "sideslip",
    "slip_left",
    "slip_right",
    "sprocket_left",
    "sprocket_right",
)
"""Columns the observation can hold (the ones with bounds in :func:`observation_bounds`)."""

Reward = Callable[[Mapping[str, float], tuple[float, float]], float]


def observation_bounds(name: str, area: tuple[float, float, float, float], v_lim: float, track_base: float):
    """(low, high) of one observation column.

    Args:
        name: a column of :data:`OBSERVABLE`.
        area: the terrain area (x0, x1, y0, y1) [m].
        v_lim: the belt speed limit, :data:`bunker.plant.MAX_SPROCKET_SPEED` times the firmware's r [m/s].
        track_base: the firmware's B [m].
    """
    x0, x1, y0, y1 = area
    bounds = {
        "x": (x0, x1),
        "y": (y0, y1),
        "yaw": (-math.pi, math.pi),
        "roll": (-math.pi, math.pi),
        "pitch": (-math.pi, math.pi),
        "v_forward": (-2 * v_lim, 2 * v_lim),
        "speed": (0.0, 2 * v_lim),
        "yaw_rate": (-4 * v_lim / track_base, 4 * v_lim / track_base),
        "sideslip": (-math.pi, math.pi),
        "slip_left": (-2.0, 2.0),
        "slip_right": (-2.0, 2.0),
        "sprocket_left": (-2 * MAX_SPROCKET_SPEED, 2 * MAX_SPROCKET_SPEED),
        "sprocket_right": (-2 * MAX_SPROCKET_SPEED, 2 * MAX_SPROCKET_SPEED),
    }
    return bounds[name]


class BunkerEnv(gymnasium.Env):
    """The Bunker Pro plant as a Gymnasium environment (the module docstring says what is in it).

    Args:
        experiment: the experiment that sets the vehicle, terrain, start pose and solver
            (:func:`bunker.spec.load_setup`; fig20: sandy loam).
        model: "reduced" or "full" (:class:`bunker.plant.Plant`).
        dt: control period [s], a multiple of the experiment's output interval (0.02 s).
        horizon: episode length [s] (truncation).
        observation: the observed columns, from :data:`OBSERVABLE`.
        v_max: speed of action +1 [m/s] (default: half the belt speed limit).
        omega_max: yaw rate of action +1 [rad/s] (default: the belt speed limit / B).
        reward: ``reward(truth, (v, omega)) -> float`` after each step (default: 0).
        overrides: :func:`bunker.spec.load_setup` overrides (``"terrain.area.x_m=[-2, 2]"`` ...).
        render_mode: None (the environment does not render; ``bunker.viz`` records a run for Rerun).

    Raises:
        ArgumentError: a bad period, horizon, observation column, limit or render mode.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        experiment: str = "fig20",
        model: str = "reduced",
        dt: float = 0.1,
        horizon: float = 30.0,
        observation: Sequence[str] = DEFAULT_OBSERVATION,
        v_max: float | None = None,
        omega_max: float | None = None,
        reward: Reward | None = None,
        overrides: Sequence[str] = (),
        render_mode: str | None = None,
    ):
        if render_mode is not None:
            raise ArgumentError(f"BunkerEnv: render_mode = {render_mode!r}; the environment has none (None)")
        self.render_mode = None
        self.setup = load_setup(experiment, overrides=list(overrides))
        self.model = model
        Plant(self.setup, model=model)  # validates the model name before anything runs
        out = self.setup.experiment.output_interval
        if not (dt > 0 and math.isfinite(dt)) or abs(dt / out - round(dt / out)) > 1e-6 * max(dt / out, 1):
            raise ArgumentError(
                f"BunkerEnv: dt = {dt!r} s must be a positive multiple of {out} s ({experiment})"
            )
        if not (horizon >= dt and math.isfinite(horizon)):
            raise ArgumentError(f"BunkerEnv: horizon = {horizon!r} s must be finite and at least dt = {dt} s")
        self.dt, self.horizon = float(dt), float(horizon)
        cm = self.setup.experiment.commanded
        v_lim = MAX_SPROCKET_SPEED * cm.wheel_radius
        self.v_max = 0.5 * v_lim if v_max is None else float(v_max)
        self.omega_max = v_lim / cm.track_base if omega_max is None else float(omega_max)
        if not (self.v_max > 0 and self.omega_max > 0):
            raise ArgumentError(f"BunkerEnv: v_max = {v_max!r}, omega_max = {omega_max!r} must be positive")
        if self.v_max + 0.5 * self.omega_max * cm.track_base > v_lim * (1 + 1e-12):
            raise ArgumentError(
                f"BunkerEnv: v_max = {self.v_max} m/s with omega_max = {self.omega_max} rad/s needs a belt "
                f"speed of {self.v_max + 0.5 * self.omega_max * cm.track_base:.4g} m/s, beyond the limit "
                f"{v_lim:.4g} m/s (+-{MAX_SPROCKET_SPEED} rad/s x r = {cm.wheel_radius} m)"
            )
        unknown = [c for c in observation if c not in OBSERVABLE]
        if unknown or not observation:
            raise ArgumentError(
                f"BunkerEnv: observation {list(observation)!r}: unknown {unknown}; "
                f"valid: {', '.join(OBSERVABLE)}"
            )
        self.observation_names = tuple(observation)
        area = self.setup.terrain.area
        lo, hi = zip(
            *(observation_bounds(c, area, v_lim, cm.track_base) for c in self.observation_names), strict=True
        )
        self.observation_space = spaces.Box(np.array(lo), np.array(hi), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._reward = reward
        self._half_length = footprint_half_length(self.setup.vehicle)
        self.plant: Plant | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode at the experiment's start pose at rest (``options`` is not used)."""
        super().reset(seed=seed)
        plant_seed = seed if seed is not None else int(self.np_random.integers(2**31))
        self.plant = Plant(self.setup, model=self.model, seed=plant_seed)
        obs = self.plant.reset()
        return self._observe(obs.truth), {"t": obs.t, "truth": dict(obs.truth)}

    def step(self, action):
        """Hold the action's command for ``dt``.

        Returns:
            (observation, reward, terminated, truncated, info), see the module docstring.
        """
        if self.plant is None:
            raise ArgumentError("BunkerEnv.step: call reset() first")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ArgumentError(f"BunkerEnv.step: action {action!r} must be two finite numbers (v, omega)")
        a = np.clip(a, -1.0, 1.0)
        command = (float(a[0]) * self.v_max, float(a[1]) * self.omega_max)
        obs = self.plant.step(self.dt, v=command[0], omega=command[1])
        truth = obs.truth
        reward = 0.0 if self._reward is None else float(self._reward(truth, command))
        x0, x1, y0, y1 = self.setup.terrain.area
        m = self._half_length
        inside = x0 + m <= truth["x"] <= x1 - m and y0 + m <= truth["y"] <= y1 - m
        truncated = obs.t >= self.horizon - 1e-9
        info = {"t": obs.t, "truth": dict(truth), "command": command}
        return self._observe(truth), reward, not inside, truncated, info

    def _observe(self, truth: Mapping[str, float]) -> np.ndarray:
        v = np.array([float(truth[c]) for c in self.observation_names])
        for i, c in enumerate(self.observation_names):
            if c == "yaw":
                v[i] = math.remainder(v[i], 2 * math.pi)
        return v


if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="bunker.gym:BunkerEnv",
        kwargs={"experiment": "fig20", "model": "reduced", "dt": 0.1, "horizon": 30.0},
    )
