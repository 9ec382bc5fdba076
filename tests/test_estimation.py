"""The Kalman filter: against naive estimates, its consistency, its batched form, and exact
sensors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

import mr_suspension_env  # noqa: F401
from mr_suspension_env.dampers import LinearDamper
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.estimation import (
    GainSchedule,
    KalmanEstimator,
    discrete_model,
    quarter_car_estimator,
    reference_damping,
)

CARS, STEPS, SETTLE = 4, 2000, 300  # 20 s episodes; errors and NIS from 3 s on
TRUE_SCALES = np.array([0.05, 0.5, 0.01, 1.0])


def drive(**kwargs):
    """Kalman estimates, true states, sensor readings and NIS of CARS cars at 0 A on the
    default road: (STEPS, CARS, 4), (STEPS, CARS, 4), (STEPS, CARS, 3), (STEPS, CARS)."""
    make = dict(num_envs=CARS, vectorization_mode="vector_entry_point", **kwargs)
    kalman = gym.make_vec("MRQuarterCar-v0", observation="kalman", **make)
    truth = gym.make_vec("MRQuarterCar-v0", observation="privileged", **make)
    sensors = gym.make_vec("MRQuarterCar-v0", observation="sensors", **make)
    for env in (kalman, truth, sensors):
        env.reset(seed=1_000_000)
    estimator = kalman.unwrapped.batch.estimator
    estimates, states, readings, nis = [], [], [], []
    action = np.full((CARS, 1), -1.0, np.float32)
    for _ in range(STEPS):
        estimates.append(kalman.step(action)[0][:, :4] * TRUE_SCALES)
        states.append(truth.step(action)[0][:, :4] * TRUE_SCALES)
        readings.append(sensors.step(action)[0][:, :3] * np.array([5.0, 50.0, 0.05]))
        y, s = estimator.innovation, estimator.innovation_covariance
        nis.append(np.einsum("ni,ni->n", y, np.linalg.solve(s, y[..., None])[..., 0]))
    return np.array(estimates), np.array(states), np.array(readings), np.array(nis)


@pytest.fixture(scope="module")
def default_ride():
    return drive()


def rms(error: np.ndarray) -> float:
    return float(np.sqrt(np.mean(error[SETTLE:] ** 2)))


def leaky_integral(acceleration: np.ndarray, cutoff: float, dt: float = 0.01) -> np.ndarray:
    """The naive velocity: the acceleration integrated (trapezoid) through a first-order high
    pass at ``cutoff`` [Hz], which removes the offset's drift."""
    w = 2 * np.pi * cutoff
    decay = np.exp(-w * dt)
    v = np.zeros_like(acceleration)
    for k in range(1, len(acceleration)):
        v[k] = decay * v[k - 1] + (1 - decay) / w * 0.5 * (acceleration[k] + acceleration[k - 1])
    return v


def test_the_filter_beats_the_best_naive_velocity_estimates(default_ride) -> None:
    """Naive: each accelerometer integrated through a high pass, the cutoff that does best
    on this very ride chosen from 0.1-3 Hz (the wheel velocity also as the naive body velocity
    minus the height sensor's low-passed difference, 5-40 Hz: worse here)."""
    from scipy import signal

    estimates, states, readings, _ = default_ride
    cutoffs = (0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0)
    naive_body = min(rms(leaky_integral(readings[..., 0], f) - states[..., 1]) for f in cutoffs)
    naive_wheel = min(rms(leaky_integral(readings[..., 1], f) - states[..., 3]) for f in cutoffs)
    rate = np.diff(readings[..., 2], axis=0, prepend=0.0) / 0.01
    best_body = leaky_integral(readings[..., 0], 0.3)
    for low in (5.0, 10.0, 20.0, 40.0):
        b, a = signal.butter(2, low, fs=100.0)
        relative = signal.lfilter(b, a, rate, axis=0)
        naive_wheel = min(naive_wheel, rms(best_body - relative - states[..., 3]))
    kalman_body = rms(estimates[..., 1] - states[..., 1])
    kalman_wheel = rms(estimates[..., 3] - states[..., 3])
    assert kalman_wheel <= 0.5 * naive_wheel  # at least 50 % below
    assert kalman_body <= 0.5 * naive_body


def test_the_innovations_are_consistent_with_the_filters_covariance(default_ride) -> None:
    """The NIS averaged over each episode inside its 95 % chi-square bounds: a consistent
    filter misses them in 5 % of episodes, so 3 of 4 must be inside (probability 0.986)."""
    nis = default_ride[3][SETTLE:]
    samples = nis.shape[0]
    low, high = stats.chi2.ppf([0.025, 0.975], 3 * samples) / samples
    inside = (nis.mean(axis=0) >= low) & (nis.mean(axis=0) <= high)
    assert inside.sum() >= 3, (nis.mean(axis=0), low, high)


def test_the_batched_filter_equals_filterpys_at_every_step() -> None:
    """Two cars in one batch, the second reset 300 updates after the first, each against its
    own filterpy filter reset at the same time."""
    config = make_config()
    batch = quarter_car_estimator(config, 2)
    singles = [KalmanEstimator(config), KalmanEstimator(config)]
    rng = np.random.default_rng(0)
    for k in range(1200):
        if k == 300:
            batch.reset(np.array([1]))
            singles[1].reset()
        reading = rng.normal(0.0, [1.0, 10.0, 0.01], size=(2, 3))
        current = 0.4 + 0.3 * np.sin(0.01 * k + np.array([0.0, 1.0]))
        x_batch = batch.update(reading, current)
        for car, single in enumerate(singles):
            np.testing.assert_allclose(
                x_batch[car], single.update(reading[car], current[car]), rtol=1e-9, atol=1e-9
            )
            np.testing.assert_allclose(batch.innovation_covariance[car], single.kf.S, rtol=1e-12)


def test_the_gain_schedule_ends_at_python_controls_steady_state_gain() -> None:
    """control.dlqe solves the filter's Riccati equation independently: its prior covariance
    P gives the steady gain P H' (H P H' + R)^-1 that the schedule's last entry holds, and
    filterpy's gain at the schedule's end is within the schedule's tolerance of it."""
    import control

    model = discrete_model(make_config())
    q = 0.5 * (model.q + model.q.T)  # Van Loan's Q, symmetric to rounding
    _, prior, _ = control.dlqe(model.f, np.eye(len(model.f)), model.h, q, model.r)
    steady = prior @ model.h.T @ np.linalg.inv(model.h @ prior @ model.h.T + model.r)
    schedule = GainSchedule(model)
    gains, _ = schedule(np.array([10**6]))
    assert schedule.complete
    np.testing.assert_allclose(gains[0], steady, rtol=1e-6, atol=1e-9 * np.abs(steady).max())
    before_end = schedule.gains[-2]
    assert np.abs(before_end - steady).max() <= 2 * GainSchedule.CONVERGED * np.abs(steady).max()


def test_with_exact_sensors_and_an_exact_model_the_estimate_is_as_good_as_the_readings() -> None:
    """A linear damper at the filter's reference damping: the model is exact but for the
    road, whose velocity the filter cannot see. Deflection and tyre deflection then follow
    the truth exactly. No sensor measures a velocity, so the body velocity can be no better
    than the exact body acceleration read at 100 Hz allows; its trapezoid integral (which
    starts, like the car, at rest) errs by about 0.6 cm/s here, and the filter by as little."""
    damper = LinearDamper(10e3, None)
    assert reference_damping(damper) == pytest.approx(10e3)
    estimates, states, readings, _ = drive(damper=damper, sensor_noise=False)
    for k in (0, 2):
        assert rms(estimates[..., k] - states[..., k]) < 1e-6 * rms(states[..., k]) + 1e-9
    integral = leaky_integral(readings[..., 0], 1e-9)
    body = rms(estimates[..., 1] - states[..., 1])
    assert body <= 1.25 * rms(integral - states[..., 1])


def test_the_wrapper_over_sensors_equals_the_kalman_mode() -> None:
    from mr_suspension_env.wrappers import KalmanObservation

    native = gym.make("MRQuarterCar-v0", observation="kalman")
    wrapped = KalmanObservation(gym.make("MRQuarterCar-v0"))
    first = native.reset(seed=7)[0], wrapped.reset(seed=7)[0]
    np.testing.assert_array_equal(*first)
    for k in range(100):
        action = np.array([np.sin(0.1 * k)], np.float32)
        np.testing.assert_allclose(native.step(action)[0], wrapped.step(action)[0], rtol=1e-12)
    with pytest.raises(ValueError, match="observation='sensors'; got 'full'"):
        KalmanObservation(gym.make("MRQuarterCar-v0", observation="full"))


def test_the_kalman_wk_observation_carries_wk_of_the_measured_acceleration() -> None:
    """The "kalman-wk" observation is the "kalman" one followed by states whose output is the
    Wk-weighted measured body acceleration: checked against python-control's own
    discretisation (zero-order hold) of the Wk transfer function, driven by the readings,
    across an autoreset (the states start from zero with each episode)."""
    import control

    from mr_suspension_env.envs.spec import observation_table
    from mr_suspension_env.metrics import wk_analog
    from mr_suspension_env.weighting import weighting_state_space

    make = dict(num_envs=2, vectorization_mode="vector_entry_point", episode_length=3.0)
    wk_env = gym.make_vec("MRQuarterCar-v0", observation="kalman-wk", **make)
    kalman = gym.make_vec("MRQuarterCar-v0", observation="kalman", **make)
    scales = np.array([scale for _, _, scale in observation_table("kalman-wk")])
    wk_env.reset(seed=7)
    kalman.reset(seed=7)
    actions = np.random.default_rng(7).uniform(-1, 1, (450, 2, 1)).astype(np.float32)
    observed = []
    for action in actions:
        with_wk, plain = wk_env.step(action)[0], kalman.step(action)[0]
        np.testing.assert_array_equal(with_wk[:, :7], plain)
        observed.append(with_wk * scales)
    observed = np.array(observed)  # (steps, cars, 13)
    _, _, c, d = weighting_state_space()
    assert np.all(d == 0.0)  # Wk has no feed-through without its low pass
    weighted = observed[..., 7:] @ c[0]
    reference = control.c2d(control.tf(*wk_analog(low_pass=False)), 0.01, method="zoh")
    # python-control's y[k + 1] = C x[k + 1] with x[k + 1] = A x[k] + B u[k]: the state after
    # the reading u[k]. Episode 1 is steps 0-299; step 300 is the autoreset, whose observation
    # is the new episode's at rest (states zero, as at a reset); episode 2 goes on from 301.
    np.testing.assert_array_equal(observed[300, :, 7:], 0.0)
    for start, stop in ((0, 300), (301, 450)):
        reading = observed[start:stop, :, 4]
        for car in range(2):
            response = control.forced_response(reference, U=np.r_[reading[:, car], 0.0])
            np.testing.assert_allclose(
                weighted[start:stop, car], response.outputs[1:], rtol=1e-7, atol=1e-9
            )


def _exact_kalman_steps(damper: str, road_class: str, speed: float, period: float = 0.01):
    """Three steps of two cars with the Kalman observation and exact sensors: finite."""
    env = gym.make_vec("MRQuarterCar-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       damper=damper, road_class=road_class, speed=speed, control_period=period,
                       observation="kalman", sensor_noise=False)  # fmt: skip
    env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(np.zeros((2, 1), dtype=np.float32))
    assert np.all(np.isfinite(obs)), (damper, road_class, speed, period)


#: Where scipy's Riccati solver fails with exact sensors (its symplectic pencil's eigenvalues
#: lie too near the unit circle), and the two ends of the range.
EXACT_SENSOR_CASES = [
    ("anfis", "F", 30.0, 0.01), ("anfis", "G", 30.0, 0.01), ("anfis", "H", 40.0, 0.01),
    ("lugre", "G", 20.0, 0.01), ("lugre", "G", 30.0, 0.01), ("lugre", "H", 5.0, 0.01),
    ("linear", "F", 20.0, 0.01), ("linear", "G", 5.0, 0.01), ("anfis", "C", 20.0, 0.02),
    ("anfis", "A", 5.0, 0.01), ("linear", "H", 40.0, 0.01),
]  # fmt: skip


@pytest.mark.parametrize(("damper", "road_class", "speed", "period"), EXACT_SENSOR_CASES)
def test_the_filter_builds_for_exact_sensors(damper, road_class, speed, period) -> None:
    """The gain table then ends where filterpy's own iteration stops changing."""
    _exact_kalman_steps(damper, road_class, speed, period)


@pytest.mark.slow
@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
def test_the_filter_builds_for_exact_sensors_on_every_road(damper: str) -> None:
    """Every ISO class at 5-40 m/s."""
    for road_class in "ABCDEFGH":
        for speed in (5.0, 10.0, 20.0, 30.0, 40.0):
            _exact_kalman_steps(damper, road_class, speed)
