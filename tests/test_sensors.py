"""The sensor models: noise and offsets as specified, from the seed, off on request."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401
from mr_suspension_env.sensors import SensorSpec, make_sensors

SCALES = np.array([5.0, 50.0, 0.05, 0.5])  # the sensors mode's scales of the four readings


def readings_at_rest(seed: int, cars: int = 64, steps: int = 200, **kwargs) -> np.ndarray:
    """(steps, cars, 4) readings of cars at rest on a flat road at 0 A (true values all 0)."""
    envs = gym.make_vec("MRQuarterCar-v0", num_envs=cars, vectorization_mode="vector_entry_point",
                        road="flat", action_mode="physical", **kwargs)  # fmt: skip
    envs.reset(seed=seed)
    out = [envs.step(np.zeros((cars, 1), np.float32))[0][:, :4] for _ in range(steps)]
    return np.array(out) * SCALES


def test_noise_and_offsets_have_the_specified_spread() -> None:
    spec = SensorSpec()
    r = readings_at_rest(0)
    noise = r[:, :, :3].std(axis=0).mean(axis=0)  # within each episode: the white noise
    np.testing.assert_allclose(noise, spec.noise, rtol=0.05)
    offsets = r[:, :, :3].mean(axis=0).std(axis=0)  # across episodes: the offsets
    np.testing.assert_allclose(offsets, spec.offset, rtol=0.25)  # 64 draws: 9 % sampling spread
    # the height sensor's rate is its difference over the 10 ms period: sqrt(2) sigma / dt
    rate = r[1:, :, 3].std(axis=0).mean()
    assert rate == pytest.approx(np.sqrt(2) * spec.height_noise / 0.01, rel=0.05)


def test_a_seed_fixes_the_noise_and_exact_sensors_read_the_truth() -> None:
    np.testing.assert_array_equal(readings_at_rest(3, 4, 20), readings_at_rest(3, 4, 20))
    assert not np.allclose(readings_at_rest(3, 4, 20), readings_at_rest(4, 4, 20))
    assert np.all(readings_at_rest(3, 4, 20, sensor_noise=False) == 0.0)
    env = gym.make("MRQuarterCar-v0", sensor_noise=False)
    env.reset(seed=1)
    for _ in range(5):
        obs, *_, info = env.step(np.array([0.3], np.float32))
    assert obs[0] * 5.0 == pytest.approx(info["body_acceleration"], rel=1e-12)
    assert obs[2] * 0.05 == pytest.approx(info["suspension_deflection"], rel=1e-12)


def test_the_road_does_not_depend_on_the_sensors() -> None:
    def deflection(noise):
        env = gym.make("MRQuarterCar-v0", sensor_noise=noise)
        env.reset(seed=5)
        return [env.step(np.array([0.0], np.float32))[-1]["suspension_deflection"]
                for _ in range(50)]  # fmt: skip

    assert deflection(True) == deflection(False)


def test_bad_sensor_specs_are_refused() -> None:
    with pytest.raises(ValueError, match=r"unknown sensor field\(s\) \['noise'\]"):
        make_sensors({"noise": 1.0})
    with pytest.raises(ValueError, match="body_noise must be a number from 0 to 1000"):
        SensorSpec(body_noise=-1.0)
    with pytest.raises(TypeError, match="sensor_noise must be"):
        make_sensors("loud")
    assert make_sensors({"body_noise": 0.0}).wheel_noise == SensorSpec().wheel_noise
