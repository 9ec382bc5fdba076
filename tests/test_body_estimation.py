"""The Kalman filter of the whole body ("kalman-body"): against the quarter car's filter where
the body decouples into quarter cars, and against the per-corner filters and the gyro on the
full car's ride."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

import mr_suspension_env  # noqa: F401 - registers the environments
from mr_suspension_env.body_estimation import body_estimator
from mr_suspension_env.envs.body_spec import corner_config, make_body_config, observation_names
from mr_suspension_env.estimation import quarter_car_estimator
from mr_suspension_env.vehicle.half_car import HalfCarParams

CARS, STEPS, SETTLE = 4, 1000, 300  # 10 s episodes; errors and NIS from 3 s on
CORNER_STATES = ("suspension_deflection", "body_velocity", "tyre_deflection", "wheel_velocity")


def test_a_body_of_two_quarter_cars_with_a_blind_gyro_is_filtered_as_two_quarter_cars():
    """At a dynamic index of 1 the half car's corners are its axles' quarter cars exactly, and
    a gyro of 10^4 rad/s noise tells the filter nothing: the body filter's estimate of each
    corner is then the quarter car's filter's (itself tested against filterpy), for the same
    readings and currents, at every update."""
    axles = HalfCarParams()
    axles = dataclasses.replace(axles, pitch_inertia=axles.sprung_mass * axles.front_distance
                                * axles.rear_distance)  # fmt: skip
    config = dataclasses.replace(make_body_config("half", vehicle=axles), gyro_noise=1e4)
    body = body_estimator(config, 2)
    quarters = [quarter_car_estimator(corner_config(config, c), 2) for c in range(2)]
    rng = np.random.default_rng(0)
    scales = np.array([0.05, 0.5, 0.01, 1.0])  # the quarter car's observation scales
    for k in range(1000):
        if k == 300:
            for estimator in (body, *quarters):
                estimator.reset(np.array([1]))
        readings = rng.normal(0.0, [1.0, 10.0, 0.01], size=(2, 2, 3))
        currents = 0.4 + 0.3 * np.sin(0.01 * k + np.array([[0.0, 1.0], [2.0, 3.0]]))
        gyro = rng.normal(0.0, 0.05, (2, 1))
        corners = body.force.corner_states(body.update(np.hstack([*readings.transpose(1, 0, 2),
                                                                  gyro]), currents))  # fmt: skip
        for c, quarter in enumerate(quarters):
            x = quarter.update(readings[:, c], currents[:, c])
            np.testing.assert_allclose(corners[:, c] / scales, x[:, :4] / scales, rtol=0,
                                       atol=1e-8)  # fmt: skip


def ride(observation: str, car: str = "full") -> tuple[np.ndarray, list[str], list]:
    """The unscaled observations (STEPS, CARS, entries) of CARS half or full cars at 0 A on the
    default road, their names, and (the body filter) each step's normalised innovation
    squared."""
    env = gym.make_vec(f"MR{car.capitalize()}Car-v0", num_envs=CARS,
                       vectorization_mode="vector_entry_point", observation=observation,
                       episode_length=STEPS / 100)  # fmt: skip
    entries = observation_names(env.unwrapped.config)
    scales = np.array([scale for _, _, scale in entries])
    env.reset(seed=1_000_000)
    action = np.full((CARS, env.unwrapped.config.corners), -1.0, np.float32)
    observations, nis = [], []
    estimator = env.unwrapped.batch.estimator
    for _ in range(STEPS - 1):
        observations.append(env.step(action)[0] * scales)
        if estimator is not None:
            y, s = estimator.innovation, estimator.innovation_covariance
            nis.append(np.einsum("ni,ni->n", y, np.linalg.solve(s, y[..., None])[..., 0]))
    return np.array(observations)[SETTLE:], [name for name, _, _ in entries], nis[SETTLE:]


@pytest.fixture(scope="module", params=["half", "full"])
def rides(request):
    modes = ("kalman-body", "kalman", "privileged")
    return request.param, {mode: ride(mode, request.param) for mode in modes}


def test_the_body_filter_estimates_the_corners_better_than_a_filter_per_corner(rides):
    """The same roads and sensors (one seed): the whole body's filter, which couples the
    corners and reads the gyro, against the quarter car's filter on each corner, in the RMS
    error of every corner state over the corners; its body rates against the gyro's readings
    (2.5 times lower on this ride)."""
    _, rides = rides
    truth, names, _ = rides["privileged"]

    def error(mode: str, name: str) -> float:
        values, columns, _ = rides[mode]
        corners = [n.removesuffix(f"_{name}") for n in names if n.endswith(f"_{name}")]
        est = np.stack([values[..., columns.index(f"{c}_{name}")] for c in corners], -1)
        true = np.stack([truth[..., names.index(f"{c}_{name}")] for c in corners], -1)
        return float(np.sqrt(np.mean((est - true) ** 2)))

    for name in CORNER_STATES:  # never worse (the half car's deflections: 0.3 % apart)
        assert error("kalman-body", name) < 1.01 * error("kalman", name), name
    # the body's velocity over each corner: 11 to 12 % lower on this ride
    assert error("kalman-body", "body_velocity") < 0.95 * error("kalman", "body_velocity")
    # the tyre deflection, which a corner's filter sees only through its wheel: by a factor
    # (3.3 to 3.5 on this ride)
    assert error("kalman-body", "tyre_deflection") < 0.5 * error("kalman", "tyre_deflection")
    values, columns, _ = rides["kalman-body"]
    for rate in [name for name in ("pitch_rate", "roll_rate") if name in columns]:
        true = truth[..., names.index(rate)]
        estimate = values[..., columns.index(rate)] - true
        gyro = values[..., columns.index(f"measured_{rate}")] - true
        assert np.sqrt(np.mean(estimate**2)) < 0.5 * np.sqrt(np.mean(gyro**2)), rate


def test_the_body_filters_innovations_are_nearly_consistent(rides):
    """The normalised innovation squared of a consistent filter is chi-square with one degree
    of freedom a reading: its mean is 14 on the full car, 7 on the half car. The body filter
    is a little overconfident (on the full car 14.4 to 15.0 by car on this ride, where a
    consistent filter's 95 % interval is 13.6 to 14.4: its white, independent road inputs leave
    out the rear wheels' delay and the tracks' coherence); asserted: each car's mean within
    10 % of the reading count, and above the interval's low end (not underconfident)."""
    car, rides = rides
    _, _, nis = rides["kalman-body"]
    nis = np.array(nis)
    readings = {"half": 2 * 3 + 1, "full": 4 * 3 + 2}[car]
    low = stats.chi2.ppf(0.025, readings * nis.shape[0]) / nis.shape[0]
    means = nis.mean(axis=0)
    assert np.all(np.abs(means / readings - 1) < 0.1), means
    assert np.all(means > low), (means, low)
