"""The road-preview sensor: its readings against the road's own elevation ahead (sine and ISO
roads, single and vector environment), its noise against its specification, and its
arguments."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import mr_suspension_env  # noqa: F401
from mr_suspension_env.engine.outputs import PREVIEW_SCALE
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv
from mr_suspension_env.roads import make_road
from mr_suspension_env.sensors import PreviewSpec

EXACT = {"noise": 0.0}


def _ahead(obs: np.ndarray, points: int) -> np.ndarray:
    return obs[..., -points:] * PREVIEW_SCALE


def test_on_a_sine_road_the_readings_are_the_elevation_ahead():
    env = gym.make("MRQuarterCar-v0", road="sine", preview=EXACT)
    times = PreviewSpec().times
    obs, _ = env.reset(seed=0)
    road = make_road("sine")
    np.testing.assert_allclose(_ahead(obs, times.size), road.elevation(times), atol=1e-15)
    for _ in range(39):
        obs, *_ = env.step(np.zeros(1, dtype=np.float32))
    np.testing.assert_allclose(
        _ahead(obs, times.size), road.elevation(0.39 + times), rtol=1e-12, atol=1e-15
    )


@pytest.mark.parametrize(
    ("road", "rtol"),
    [("iso8608", 1e-12), ("iso8608_harmonic", 1e-5)],  # the harmonic road is stored in float32
)
def test_on_iso_roads_each_car_reads_its_own_road_ahead(road, rtol):
    """The filter road (the core's own) and the harmonic one (sampled in numpy)."""
    seeds = [3, 4, 5]
    env = MRQuarterCarVectorEnv(
        3, road=road, observation="kalman", preview={"noise": 0.0, "points": 11}
    )
    env.reset(seed=seeds)
    history = []
    for _ in range(30):
        obs, *_ = env.step(np.zeros((3, 1)))
        history.append(_ahead(obs, 11))
    times = np.linspace(0.0, 0.5, 11)
    profile = copy.deepcopy(env.config.road)  # the harmonic road's length follows the episode
    for car, seed in enumerate(seeds):
        profile.reset(seeding.np_random(seed)[0])  # the road the car's generator draws first
        expected = profile.elevation(0.30 + times)
        np.testing.assert_allclose(history[-1][car], expected, rtol=rtol, atol=rtol * 1e-2)
    # what the sensor read 0.05 s (5 steps) ahead is what lies under the wheel 5 steps later
    np.testing.assert_allclose(history[-1][:, 0], history[-6][:, 1], rtol=rtol, atol=1e-15)


def test_the_noise_has_the_specified_spread_and_follows_the_seed():
    spec = {"noise": 2e-3, "points": 5}
    exact = MRQuarterCarVectorEnv(64, road="sine", preview={**spec, "noise": 0.0})
    noisy = MRQuarterCarVectorEnv(64, road="sine", preview=spec)
    a, _ = exact.reset(seed=10)
    b, _ = noisy.reset(seed=10)
    errors = [_ahead(b, 5) - _ahead(a, 5)]
    for _ in range(20):
        a, *_ = exact.step(np.zeros((64, 1)))
        b, *_ = noisy.step(np.zeros((64, 1)))
        errors.append(_ahead(b, 5) - _ahead(a, 5))
    errors = np.array(errors)  # (steps, cars, points)
    assert errors.std() == pytest.approx(2e-3, rel=0.05)  # 6,720 readings
    assert abs(errors.mean()) < 2e-4
    # independent draws: no reading's noise repeats across cars, steps or points, and
    # neighbours in each direction are uncorrelated
    assert np.unique(errors).size == errors.size
    for axis in range(3):
        a, b = np.moveaxis(errors, axis, 0)[:-1].ravel(), np.moveaxis(errors, axis, 0)[1:].ravel()
        assert abs(np.corrcoef(a, b)[0, 1]) < 0.1
    again = MRQuarterCarVectorEnv(64, road="sine", preview=spec)
    c, _ = again.reset(seed=10)
    np.testing.assert_array_equal(c, noisy.reset(seed=10)[0])


def test_the_preview_entries_extend_the_observation_and_leave_the_rest():
    plain = gym.make("MRQuarterCar-v0", observation="kalman")
    seen = gym.make("MRQuarterCar-v0", observation="kalman", preview=True)
    assert seen.observation_space.shape[0] == plain.observation_space.shape[0] + 21
    a, _ = plain.reset(seed=1)
    b, _ = seen.reset(seed=1)
    for _ in range(5):
        a, *_ = plain.step(np.zeros(1, dtype=np.float32))
        b, *_ = seen.step(np.zeros(1, dtype=np.float32))
    np.testing.assert_array_equal(a, b[: a.size])  # same road, same sensor noise


@pytest.mark.parametrize(
    ("preview", "message"),
    [
        ({"points": 1}, "points must be an integer from 2 to 1000"),
        ({"horizon": -0.5}, r"horizon must lie in \(0, 10\] s"),
        ({"horizon": True}, r"horizon must lie in \(0, 10\] s"),
        ({"noise": float("nan")}, "noise must lie in"),
        ({"range": 5}, r"unknown preview field\(s\) \['range'\]"),
        ("yes", "preview must be True, False, a PreviewSpec"),
    ],
)
def test_bad_preview_arguments_say_what_is_allowed(preview, message):
    with pytest.raises((ValueError, TypeError), match=message):
        gym.make("MRQuarterCar-v0", preview=preview)
