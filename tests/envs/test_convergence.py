"""Integrator convergence, the damper's training domain on the default road, and robustness."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import mr_suspension_env  # noqa: F401
from mr_suspension_env.envs.batch import QuarterCarBatch
from mr_suspension_env.envs.spec import make_config

CURRENTS = np.array([0.0, 0.4, 0.8])
KEYS = ("body_acceleration_rms", "deflection_rms", "dynamic_tyre_load_rms")


def constant_current_run(substeps: int | None, damper: str = "anfis", duration: float = 20.0):
    """20 s on the default road (class C, 20 m/s), one car per constant current, same road."""
    config = make_config(damper=damper, substeps=substeps, action_mode="physical")
    batch = QuarterCarBatch(config, len(CURRENTS))
    for i in range(len(CURRENTS)):
        batch.reset(i, seeding.np_random(2024)[0])
    refined = 0
    for _ in range(round(duration / config.control_period)):
        refined = max(refined, batch.refinement())
        batch.step(CURRENTS)
    return [batch.metrics.result(i) for i in range(len(CURRENTS))], config.substeps, refined


@pytest.fixture(scope="module")
def default_run():
    return constant_current_run(None)


@pytest.mark.parametrize("damper", ["anfis", "lugre"])
def test_default_step_is_converged(default_run, damper: str) -> None:
    """RMS figures within 1 % of a run with a 10 times finer step, at 0, 0.4 and 0.8 A.

    The LuGre state is stiff enough on this road that the core refines some periods.
    """
    coarse, substeps, refined = (
        default_run if damper == "anfis" else constant_current_run(None, damper)
    )
    assert refined == 1 if damper == "anfis" else refined > 1
    fine, _, _ = constant_current_run(10 * substeps, damper)
    for c, f in zip(coarse, fine, strict=True):
        for key in KEYS:
            assert c[key] == pytest.approx(f[key], rel=0.01)


def test_default_vehicle_keeps_the_damper_in_the_anfis_ellipse(default_run) -> None:
    """At 0 A and 0.8 A at least 95 % of the time inside the published network's ellipse."""
    results, _, _ = default_run
    assert results[0]["out_of_domain_share"] <= 0.05
    assert results[2]["out_of_domain_share"] <= 0.05


def random_action_rollout(damper: str, road_class: str, n_cars: int, steps: int) -> None:
    vec = gym.make_vec(
        "MRQuarterCar-v0",
        num_envs=n_cars,
        vectorization_mode="vector_entry_point",
        damper=damper,
        road_class=road_class,
        episode_length=steps * 0.01,
    )
    obs, _ = vec.reset(seed=3)
    vec.action_space.seed(3)
    for _ in range(steps):
        obs, reward, _, _, info = vec.step(vec.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        assert np.all(info["tyre_force"] >= 0)
        assert np.all(np.abs(info["damper_force"]) < 1e5)


@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
@pytest.mark.parametrize("road_class", list("ABCDE"))
def test_random_actions_stay_finite(damper: str, road_class: str) -> None:
    random_action_rollout(damper, road_class, n_cars=8, steps=250)  # 2,000 car-steps


@pytest.mark.slow
@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
@pytest.mark.parametrize("road_class", list("ABCDE"))
def test_random_actions_stay_finite_for_1e5_steps(damper: str, road_class: str) -> None:
    random_action_rollout(damper, road_class, n_cars=50, steps=2000)  # 100,000 car-steps


def bounded_everywhere(cars: int, steps: int = 163) -> None:
    """Random currents for ``steps`` periods on ``cars`` cars of each of three dampers, ISO
    classes A-H at 10-40 m/s: every state finite (the step raises otherwise), and the LuGre
    damper's peak body acceleration of the same order as the ANFIS one's on the same roads (it
    reached 6e9 m/s^2 on class G at 30 m/s with the refinement chosen once per period)."""
    peaks: dict[str, list[float]] = {}
    for damper in ("anfis", "lugre", "linear"):
        for road_class in "ABCDEFGH":
            for speed in (10.0, 20.0, 30.0, 40.0):
                envs = gym.make_vec("MRQuarterCar-v0", num_envs=cars, damper=damper,
                                    vectorization_mode="vector_entry_point",
                                    road_class=road_class, speed=speed)  # fmt: skip
                envs.reset(seed=1)
                rng = np.random.default_rng(0)
                peak = 0.0
                for _ in range(steps):
                    action = rng.uniform(-1.0, 1.0, (cars, 1)).astype(np.float32)
                    obs, *_, info = envs.step(action)
                    assert np.all(np.isfinite(obs))
                    peak = max(peak, float(np.abs(info["body_acceleration"]).max()))
                peaks.setdefault(damper, []).append(peak)
    ratio = np.array(peaks["lugre"]) / np.array(peaks["anfis"])
    assert np.all((ratio > 1 / 3) & (ratio < 3)), ratio


def test_every_damper_stays_bounded_on_every_road_class_at_any_speed() -> None:
    bounded_everywhere(cars=8)  # x 163 steps x 32 roads x 3 dampers: 1.25e5 car-steps


@pytest.mark.slow
def test_every_damper_stays_bounded_for_1e6_car_steps() -> None:
    bounded_everywhere(cars=64)  # 1.0e6 car-steps
