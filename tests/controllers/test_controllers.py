"""The classical controllers: laws on hand-made states, LQR against python-control on an
independently written model, bounds, batches, and what they refuse."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy import signal

import mr_suspension_env  # noqa: F401
import mr_suspension_env.controllers as c
from mr_suspension_env.envs.spec import observation_table
from mr_suspension_env.vehicle import QuarterCarParams

control = pytest.importorskip("control")

EVERY = [
    lambda env: c.Constant(env, 0.3),
    c.SkyhookOnOff,
    c.Skyhook,
    c.Groundhook,
    c.HybridSkyGround,
    c.ADD,
    c.SHADD,
    c.LQR,
    lambda env: c.LQR(env, mapping="continuous"),
    lambda env: c.LQR(env, shaped=False),
    c.MPC,
]


def make_env(observation: str = "privileged", **kwargs):
    return gym.make("MRQuarterCar-v0", observation=observation, **kwargs)


def observe(env, **values: float) -> np.ndarray:
    """An observation of ``env`` whose entries have the given physical values (others 0)."""
    table = observation_table(env.unwrapped.config.observation)
    return np.array([values.get(name, 0.0) / scale for name, _, scale in table])


def current_of(controller, obs: np.ndarray) -> float:
    action, _ = controller.predict(obs)
    return round(float(0.4 * (action[0] + 1.0)), 6)  # normalized float32 action -> A


def test_on_off_laws_switch_where_the_papers_say() -> None:
    env = make_env()
    sky, add = c.SkyhookOnOff(env, on_current=0.8), c.ADD(env, on_current=0.8)
    shadd = c.SHADD(env, alpha=2 * math.pi, on_current=0.8)
    # body rising, suspension extending: the damper force pulls the body down -> hard
    assert current_of(sky, observe(env, body_velocity=0.1, wheel_velocity=0.0)) == 0.8
    # body rising, suspension compressing: the damper would push the body up -> soft
    assert current_of(sky, observe(env, body_velocity=0.1, wheel_velocity=0.3)) == 0.0
    # ADD: a_s v_rel > 0 -> hard
    assert current_of(add, observe(env, body_acceleration=1.0, body_velocity=0.1)) == 0.8
    assert current_of(add, observe(env, body_acceleration=-1.0, body_velocity=0.1)) == 0.0
    # SH-ADD: |a_s| < alpha |v_s| follows skyhook, |a_s| > alpha |v_s| follows ADD
    slow = observe(env, body_acceleration=-0.1, body_velocity=0.1)  # skyhook: hard, ADD: soft
    fast = observe(env, body_acceleration=-5.0, body_velocity=0.1)
    assert current_of(shadd, slow) == 0.8
    assert current_of(shadd, fast) == 0.0
    # on what a car measures: the accelerometer and the height sensor's rate
    sensors = make_env("sensors")
    add_measured = c.ADD(sensors, on_current=0.8)
    reading = observe(sensors, measured_body_acceleration=1.0, measured_deflection_rate=0.1)
    assert current_of(add_measured, reading) == 0.8
    reading = observe(sensors, measured_body_acceleration=1.0, measured_deflection_rate=-0.1)
    assert current_of(add_measured, reading) == 0.0
    # the hard state's current is a parameter, its default the tuned one
    hard = observe(env, body_acceleration=1.0, body_velocity=0.1)
    assert current_of(c.ADD(env, on_current=0.3), hard) == 0.3
    assert current_of(c.ADD(env), hard) == c.ADD.ON_CURRENT


def test_continuous_skyhook_and_groundhook_ask_the_inverse_model_for_their_force() -> None:
    env = make_env(action_mode="physical")
    vehicle, damper = env.unwrapped.config.vehicle, env.unwrapped.config.damper
    r = vehicle.motion_ratio
    d, v_s, v_u = 0.01, 0.05, -0.05  # extending at 0.1 m/s
    obs = observe(env, suspension_deflection=d, body_velocity=v_s, wheel_velocity=v_u)
    for controller, force in (
        (c.Skyhook(env, c_sky=8000.0), 8000.0 * v_s / r),  # body force -c v_s = -r F
        (c.Groundhook(env, c_gnd=8000.0), -8000.0 * v_u / r),  # wheel force -c v_u = +r F
    ):
        current = float(controller.predict(obs)[0][0])
        assert 0.0 < current < 0.8
        reached = damper.force(r * d, r * (v_s - v_u), current)
        assert reached == pytest.approx(force, rel=0.02)
    # compressing while the body rises: skyhook would need the damper to push -> least current
    push = observe(env, suspension_deflection=d, body_velocity=0.05, wheel_velocity=0.2)
    assert float(c.Skyhook(env).predict(push)[0][0]) == 0.0


def wk_weighting_by_hand():
    """ISO 2631-1 Wk's high pass, transition and upward step, written from the standard."""
    w1, w3, w4, w5, w6 = (2 * math.pi * f for f in (0.4, 12.5, 12.5, 2.37, 3.35))
    q1, q4, q5, q6 = 1 / math.sqrt(2), 0.63, 0.91, 0.91
    high = signal.TransferFunction([1, 0, 0], [1, w1 / q1, w1**2])
    transition = signal.TransferFunction([1 / w3, 1], [1 / w4**2, 1 / (q4 * w4), 1])
    step = signal.TransferFunction([1, w5 / q5, w5**2], [1, w6 / q6, w6**2])
    num = np.polymul(np.polymul(high.num, transition.num), step.num)
    den = np.polymul(np.polymul(high.den, transition.den), step.den)
    return signal.tf2ss(num, den)


@pytest.mark.parametrize("shaped", [True, False])
def test_lqr_gain_equals_python_control_on_an_independent_model(shaped: bool) -> None:
    p = QuarterCarParams()
    ms, mu, ks, kt, r = (p.sprung_mass, p.unsprung_mass, p.spring_stiffness,
                         p.tyre_stiffness, p.motion_ratio)  # fmt: skip
    # x = (d, v_s, z_u - z_r, v_u); m_s a_s = -k d - r F; m_u a_u = k d + r F - k_t (z_u - z_r)
    a = np.array([[0, 1, 0, -1], [-ks / ms, 0, 0, 0], [0, 0, 0, 1], [ks / mu, 0, -kt / mu, 0]])
    b = np.array([[0], [-r / ms], [0], [r / mu]])
    c_acc, d_acc = np.array([[-ks / ms, 0, 0, 0]]), np.array([[-r / ms]])
    if shaped:
        aw, bw, cw, dw = wk_weighting_by_hand()
        n = aw.shape[0]
        a = np.block([[a, np.zeros((4, n))], [bw @ c_acc, aw]])
        b = np.vstack([b, bw @ d_acc])
        c_acc, d_acc = np.hstack([dw @ c_acc, cw]), dw @ d_acc
    q_d, q_t, q_f = 0.1, 0.3, 0.5
    defl = np.zeros((1, a.shape[0]))
    defl[0, 0] = 1 / 0.02
    tyre = np.zeros((1, a.shape[0]))
    tyre[0, 2] = -kt / (0.3 * p.static_tyre_load)
    q = c_acc.T @ c_acc + q_d * defl.T @ defl + q_t * tyre.T @ tyre
    n_cross = c_acc.T @ d_acc
    r_cost = d_acc.T @ d_acc + q_f / 1e6
    expected, _, _ = control.lqr(a, b, q, r_cost, n_cross)
    controller = c.LQR(make_env(), deflection=q_d, tyre_load=q_t, force=q_f, shaped=shaped)
    np.testing.assert_allclose(controller.gain, np.asarray(expected)[0], rtol=1e-6)


@pytest.mark.parametrize("make", EVERY)
@pytest.mark.parametrize("action_mode", ["normalized", "physical"])
def test_every_controller_stays_in_range_and_batches_agree_with_single(make, action_mode):
    env = make_env(action_mode=action_mode)
    space = env.action_space
    rng = np.random.default_rng(1)
    obs = rng.normal(0.0, 3.0, (64, space.shape[0] * 0 + env.observation_space.shape[0]))
    obs[:8] *= 1e3  # far beyond any road
    batch_controller, single_controller = make(env), make(env)
    actions, _ = batch_controller.predict(obs)
    assert actions.shape == (64, 1) and actions.dtype == np.float32
    assert np.all(actions >= space.low) and np.all(actions <= space.high)
    single = np.array([single_controller.predict(row)[0] for row in obs])
    # LQR's filter states differ between one batch step and 64 single steps; the rest agree
    if not isinstance(batch_controller, c.LQR) or not batch_controller.shaped:
        np.testing.assert_allclose(single, actions, rtol=1e-6, atol=1e-7)


def test_a_shaped_lqr_batch_agrees_with_one_controller_per_car() -> None:
    env = make_env()
    rng = np.random.default_rng(2)
    obs = rng.normal(0.0, 1.0, (5, 4, env.observation_space.shape[0]))  # 5 steps of 4 cars
    batch = c.LQR(env)
    singles = [c.LQR(env) for _ in range(4)]
    for step in obs:
        together = batch.predict(step)[0][:, 0]
        apart = [s.predict(row)[0][0] for s, row in zip(singles, step, strict=True)]
        np.testing.assert_allclose(together, apart, atol=1e-7)


def test_a_controller_refuses_an_observation_mode_without_its_quantities() -> None:
    with pytest.raises(ValueError, match=r"Skyhook needs .*'sensors' lacks \['body_velocity'\]"
                       r".*\['full', 'privileged', 'kalman', 'kalman-wk'\]"):  # fmt: skip
        c.Skyhook(make_env("sensors"))
    with pytest.raises(ValueError, match=r"SHADD .* \['privileged', 'kalman', 'kalman-wk'\]"):
        c.SHADD(make_env("full"))
    c.ADD(make_env("sensors"))  # what a car measures is enough for ADD
    c.SHADD(make_env("kalman"))  # and the Kalman estimate for everything
    with pytest.raises(ValueError, match=r"shape \(7,\) or \(n, 7\)"):
        c.ADD(make_env()).predict(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        c.ADD(make_env()).predict(np.full(7, np.nan))
    with pytest.raises(TypeError, match="MR quarter-car environment"):
        c.ADD(gym.make("CartPole-v1"))
    with pytest.raises(TypeError, match=r"on the half and full car: PerCorner\(env, law\)"):
        c.Skyhook(gym.make("MRFullCar-v0"))
    with pytest.raises(ValueError, match=r"current must lie in \[0.0, 0.8\] A"):
        c.Constant(make_env(), 1.0)


@pytest.mark.parametrize("observation", ["privileged", "kalman"])
def test_the_controllers_drive_a_vector_environment_with_one_call_per_step(observation) -> None:
    envs = gym.make_vec("MRQuarterCar-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        observation=observation, episode_length=0.2)  # fmt: skip
    controller = c.Skyhook(envs)
    obs, _ = envs.reset(seed=0)
    for _ in range(20):
        action, _ = controller.predict(obs)
        obs, _, _, _, info = envs.step(action)
    assert np.all(info["command"] >= 0.0) and np.any(info["command"] > 0.0)
