"""The Gymnasium wrapper (issue 12, item 6): Gymnasium's own checker, the spaces, the episode's ends."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gym = pytest.importorskip(
    "gymnasium", reason="Gymnasium is not installed: the optional 'gym' extra (pip install -e '.[gym]')"
)
from gymnasium.utils.env_checker import check_env  # noqa: E402

import bunker.gym as bgym  # noqa: E402
from bunker.errors import ArgumentError  # noqa: E402
from bunker.plant import MAX_SPROCKET_SPEED, PlantError  # noqa: E402


def test_gymnasium_env_checker_passes_without_a_warning_on_the_reduced_model():
    """gymnasium.utils.env_checker.check_env on the registered id (reduced model, sandy loam): the API,
    the seeding and step determinism, fresh data per call; none of its warnings (e.g. on unbounded or
    unnormalised spaces) is raised."""
    env = gym.make(bgym.ENV_ID, horizon=2.0)
    assert env.spec.id == "bunker/Bunker-v0" and env.spec.kwargs["model"] == "reduced"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_action_maps_through_the_firmware_and_observation_is_the_truth():
    """Action (1, -0.5) commands v_max and -omega_max / 2 (defaults: half the belt speed limit and the
    limit / B), which the plant turns into sprocket references by the firmware map; the observation is
    the named truth columns with yaw wrapped; actions beyond the box are clipped."""
    env = gym.make(bgym.ENV_ID, observation=("x", "yaw", "sprocket_left", "slip_left"), dt=0.04).unwrapped
    setup = env.setup
    r, B = setup.experiment.commanded.wheel_radius, setup.experiment.commanded.track_base
    v_lim = MAX_SPROCKET_SPEED * r
    assert env.v_max == pytest.approx(v_lim / 2) and env.omega_max == pytest.approx(v_lim / B)
    obs, info = env.reset(seed=3)
    assert env.plant.seed == 3 and info["t"] == 0.0
    obs, reward, terminated, truncated, info = env.step(np.array([1.0, -0.5], np.float32))
    v, w = info["command"]
    assert (v, w) == pytest.approx((v_lim / 2, -v_lim / B / 2))
    truth = info["truth"]
    assert truth["sprocket_ref_right"] == pytest.approx((v + w * B / 2) / r)  # 25 rad/s: turning right
    assert truth["sprocket_ref_left"] == pytest.approx((v - w * B / 2) / r)
    assert reward == 0.0 and not terminated and not truncated and info["t"] == pytest.approx(0.04)
    expect = [
        truth["x"],
        math.remainder(truth["yaw"], 2 * math.pi),
        truth["sprocket_left"],
        truth["slip_left"],
    ]
    np.testing.assert_allclose(obs, expect)
    for _ in range(50):  # pivot left past yaw = pi (fig20 starts at 2.64 rad)
        obs, _, _, _, info = env.step(np.array([0.0, 0.3]))
        if info["truth"]["yaw"] > math.pi + 0.2:
            break
    assert obs[1] == pytest.approx(info["truth"]["yaw"] - 2 * math.pi) and obs in env.observation_space
    _, _, _, _, info = env.step(np.array([3.0, 0.0]))
    assert info["command"] == pytest.approx((v_lim / 2, 0.0))


def test_episode_truncates_at_the_horizon_and_terminates_off_the_terrain():
    """Truncated exactly at the horizon; terminated as soon as the footprint (RP +- 0.529 m) leaves the
    terrain's area (here shrunk to x in [-1, 1] m by an override) while driving; the reward function
    sees the truth and the command."""
    env = gym.make(bgym.ENV_ID, horizon=0.3).unwrapped
    env.reset(seed=0)
    ends = [env.step(np.zeros(2))[3] for _ in range(3)]
    assert ends == [False, False, True]

    seen = []
    env = gym.make(
        bgym.ENV_ID,
        overrides=["terrain.area.x_m=[-1.0, 1.0]"],
        reward=lambda truth, cmd: seen.append((truth["t"], cmd)) or -truth["speed"],
    ).unwrapped
    env.reset(seed=0)
    steps = 0
    while steps < 40:
        obs, reward, terminated, truncated, info = env.step(np.array([0.2, 0.0]))
        steps += 1
        assert reward == -info["truth"]["speed"]
        if terminated:
            break
    assert terminated and 3 < steps < 30 and not truncated
    x = info["truth"]["x"]
    assert x < -1.0 + env._half_length and obs in env.observation_space  # fig20 heads to -x
    assert seen[-1] == (pytest.approx(info["t"]), pytest.approx((0.2 * env.v_max, 0.0)))


def test_bad_arguments_are_named():
    with pytest.raises(ArgumentError, match="observation.*unknown \\['imu_ax'\\]"):
        gym.make(bgym.ENV_ID, observation=("x", "imu_ax"))
    with pytest.raises(ArgumentError, match="beyond the limit"):
        gym.make(bgym.ENV_ID, v_max=5.0)
    with pytest.raises(ArgumentError, match="multiple of 0.02"):
        gym.make(bgym.ENV_ID, dt=0.03)
    with pytest.raises(PlantError, match="model 'fast' unknown"):
        gym.make(bgym.ENV_ID, model="fast")
    env = gym.make(bgym.ENV_ID).unwrapped
    with pytest.raises(ArgumentError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ArgumentError, match="two finite numbers"):
        env.step(np.array([np.nan, 0.0]))
