"""Controllers of the half and full car: the quarter-car laws on each corner, the body LQR."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401 - registers the environments
from mr_suspension_env.controllers import ADD, BodyLQR, Constant, PerCorner, Skyhook
from mr_suspension_env.controllers.corners import design
from mr_suspension_env.envs.body_spec import make_body_config
from mr_suspension_env.vehicle.half_car import HalfCarParams

QUARTERS = HalfCarParams(sprung_mass=900.0, pitch_inertia=900.0 * 1.4 * 1.4, front_distance=1.4,
                         rear_distance=1.4, spring_stiffness=(35e3, 35e3))  # fmt: skip


@pytest.mark.parametrize("law, quarter_mode, body_mode", [
    (Skyhook, "privileged", "privileged"), (ADD, "sensors", "sensors"),
    (Skyhook, "kalman", "kalman"),
])  # fmt: skip
def test_a_corner_law_drives_as_the_quarter_cars_on_that_corner(law, quarter_mode, body_mode):
    """A half car of two quarter cars (dynamic index 1): the front corner's law reads what the
    quarter car's law reads on the same road, and sets the same currents, step by step (on
    "kalman" through the same filter: the corner's quarter-car filter)."""
    kwargs = {"sensor_noise": False}
    quarter = gym.make("MRQuarterCar-v0", observation=quarter_mode, **kwargs)
    half = gym.make("MRHalfCar-v0", vehicle=QUARTERS, observation=body_mode, **kwargs)
    q_law, h_law = law(quarter), PerCorner(half, law)
    q_obs, _ = quarter.reset(seed=9)
    h_obs, _ = half.reset(seed=9)
    for _ in range(150):
        q_action, _ = q_law.predict(q_obs)
        h_action, _ = h_law.predict(h_obs)
        np.testing.assert_allclose(h_action[0], q_action[0], rtol=0, atol=1e-6)
        q_obs, *_ = quarter.step(q_action)
        h_obs, *_ = half.step(h_action)
    assert np.ptp(q_obs) > 0


def test_per_corner_batches_and_action_modes():
    env = gym.make_vec("MRFullCar-v0", num_envs=3, vectorization_mode="vector_entry_point",
                       action_mode="physical")  # fmt: skip
    obs, _ = env.reset(seed=0)
    action, _ = PerCorner(env, Constant, current=0.3).predict(obs)
    assert action.shape == (3, 4) and np.allclose(action, 0.3)
    single = gym.make("MRFullCar-v0")
    action, _ = PerCorner(single, Constant, current=0.8).predict(single.reset(seed=0)[0])
    assert action.shape == (4,) and np.allclose(action, 1.0)  # normalized: 0.8 A is +1
    with pytest.raises(ValueError, match="shape"):
        PerCorner(single, Constant).predict(np.zeros(3))
    with pytest.raises(TypeError, match="half or full car"):
        PerCorner(gym.make("MRQuarterCar-v0"), Constant)
    with pytest.raises(TypeError, match="quarter-car law"):
        PerCorner(single, BodyLQR)
    with pytest.raises(ValueError, match=r"half and full car's modes it runs on: \['kalman'"):
        PerCorner(single, Skyhook)  # "sensors" has no body velocity


@pytest.mark.parametrize("shaped", [False, True])
@pytest.mark.parametrize("kind", ["half"])
def test_the_body_lqr_gain_minimises_its_cost(kind, shaped):
    """Under white road velocity at every wheel the stationary cost of F = -K x is
    tr(Sigma (Q - N K - K^T N^T + K^T R K)), Sigma from python-control's Lyapunov solver (not
    the Riccati equation the design solves): the design's K costs less than gains changed
    by 10 % either way and than random changes of 5 % of each entry. (The half car only: the
    full car's state has eight corner positions for seven degrees of freedom, and their
    redundant combination, the road's warp, is a random walk under white road velocity, so
    no gain has a finite stationary cost there.) Shaped, the state holds the weightings'
    states, which the road does not drive directly."""
    import control

    from mr_suspension_env.vehicle import full_car, half_car

    config = make_body_config(kind, observation="privileged")
    lqr = design(config, **BodyLQR.TUNED[shaped], shaped=shaped)
    n = config.corners
    road = (half_car if kind == "half" else full_car).linear_state_space(config.vehicle)[1][:, n:]
    road = np.vstack([road, np.zeros((lqr.a.shape[0] - road.shape[0], n))])

    def cost(gain):
        sigma = control.lyap(lqr.a - lqr.b @ gain, road @ road.T)
        weight = lqr.q - lqr.n @ gain - gain.T @ lqr.n.T + gain.T @ lqr.r @ gain
        return np.trace(sigma @ weight)

    best = cost(lqr.gain)
    assert np.all(np.linalg.eigvals(lqr.a - lqr.b @ lqr.gain).real < 0)
    rng = np.random.default_rng(0)
    others = [
        lqr.gain * 0.9,
        lqr.gain * 1.1,
        *(lqr.gain * (1 + 0.05 * rng.standard_normal(lqr.gain.shape)) for _ in range(5)),
    ]
    assert all(best < cost(k) for k in others)


def test_the_full_cars_lqr_is_the_limit_of_a_vanishing_discount():
    """The full car's road warp is a mode at 0 that no damper moves: the closed loop keeps it
    and damps every other mode, and the gain is the limit of a vanishing discount."""
    config = make_body_config("full", observation="privileged")
    weights = {"deflection": 0.03, "tyre_load": 0.3, "force": 0.3}
    lqr = design(config, **weights)
    finer = design(config, **weights, discount=1e-7)
    np.testing.assert_allclose(lqr.gain, finer.gain, rtol=1e-4, atol=1e-6 * np.abs(lqr.gain).max())
    eigenvalues = np.linalg.eigvals(lqr.a - lqr.b @ lqr.gain)
    slow = np.abs(eigenvalues) < 1e-6
    assert slow.sum() == 1 and np.all(eigenvalues[~slow].real < -0.5)
    warp = np.zeros(lqr.a.shape[0])
    warp[[0, 3, 7, 10]], warp[[1, 2, 8, 9]] = 1.0, -1.0  # deflections + tyre deflections
    np.testing.assert_allclose(warp @ lqr.a, 0.0, atol=1e-9)  # untouched by every state
    np.testing.assert_allclose(warp @ lqr.b, 0.0, atol=1e-12)  # and by every damper


def test_the_body_lqr_reads_the_true_state_of_either_mode_and_maps_two_ways():
    """On "full" and on "privileged" (the same state, other entries around it) the unshaped
    LQR sets the same currents; clipped-optimal sets only the least and the largest current."""
    envs = {mode: gym.make("MRFullCar-v0", observation=mode, action_mode="physical")
            for mode in ("full", "privileged")}  # fmt: skip
    obs = {mode: env.reset(seed=3)[0] for mode, env in envs.items()}
    laws = {mode: BodyLQR(env, shaped=False) for mode, env in envs.items()}
    clipped = BodyLQR(envs["full"], mapping="clipped", shaped=False)
    seen = set()
    for _ in range(100):
        actions = {mode: laws[mode].predict(obs[mode])[0] for mode in envs}
        np.testing.assert_allclose(actions["full"], actions["privileged"], rtol=1e-12)
        seen |= set(np.round(clipped.predict(obs["full"])[0].astype(float), 6).tolist())
        obs = {mode: env.step(actions[mode])[0] for mode, env in envs.items()}
    assert seen == {0.0, 0.8}
    with pytest.raises(ValueError, match="mapping"):
        BodyLQR(envs["full"], mapping="on-off", shaped=False)


def test_the_body_lqr_needs_the_whole_state():
    with pytest.raises(ValueError, match="kalman-body"):
        BodyLQR(gym.make("MRFullCar-v0"))
    with pytest.raises(ValueError, match="shaped=False"):
        BodyLQR(gym.make("MRFullCar-v0", observation="full"))
    with pytest.raises(ValueError, match="force weight"):
        BodyLQR(gym.make("MRFullCar-v0", observation="privileged"), force=0.0)


@pytest.mark.parametrize("kind", ["half", "full"])
def test_the_shaped_cost_weighs_the_seat_by_wk_and_the_rotations_by_we(kind):
    """The shaped design's plant, augmented by the weightings' states, gives each comfort
    signal through its weighting as python-control's series connection of the unshaped
    signal and the weighting's state space does (0.5-20 Hz, 1e-8); its cost holds these
    weighted outputs where the unshaped design holds the signals, its other terms unchanged."""
    import control

    from mr_suspension_env.controllers.corners import REFERENCES, comfort_signals
    from mr_suspension_env.weighting import weighting_state_space

    config = make_body_config(kind)
    shaped = design(config, deflection=0.03, tyre_load=0.3, force=0.3, shaped=True)
    plain = design(config, deflection=0.03, tyre_load=0.3, force=0.3, shaped=False)
    cs, ds, _ = comfort_signals(config)
    # python-control's cascade of each unshaped signal and its weighting, against the shaped
    # plant's output of the weighting's states (C_w w + D_w s: the shaped comfort output)
    frequencies = 2 * np.pi * np.geomspace(0.5, 20.0, 15)
    k, lin = cs.shape[0], plain.a.shape[0]
    q_rest = plain.q - cs.T @ cs / REFERENCES["comfort"] ** 2  # deflection and tyre terms
    n_rest = plain.n - cs.T @ ds / REFERENCES["comfort"] ** 2
    q, cross, at = np.zeros_like(shaped.q), np.zeros_like(shaped.n), lin
    q[:lin, :lin], cross[:lin] = q_rest, n_rest
    for j, weighting in enumerate(("Wk", "We", "We")[:k]):
        a_w, b_w, c_w, d_w = weighting_state_space(weighting)
        signal = control.ss(plain.a, plain.b, cs[j : j + 1], ds[j : j + 1])
        expected = control.series(signal, control.ss(a_w, b_w, c_w, d_w))
        c_out = np.zeros((1, shaped.a.shape[0]))
        c_out[0, :lin], c_out[0, at : at + len(a_w)] = d_w @ cs[j : j + 1], c_w
        d_out = d_w @ ds[j : j + 1]
        got = control.ss(shaped.a, shaped.b, c_out, d_out)
        np.testing.assert_allclose(control.frequency_response(got, frequencies).frdata,
                                   control.frequency_response(expected, frequencies).frdata,
                                   rtol=1e-8)  # fmt: skip
        q += c_out.T @ c_out / REFERENCES["comfort"] ** 2
        cross += c_out.T @ d_out / REFERENCES["comfort"] ** 2
        at += len(a_w)
    # the cost: the weighted outputs in place of the plain ones, the other terms unchanged
    np.testing.assert_allclose(shaped.q, q, rtol=1e-9, atol=1e-12 * np.abs(q).max())
    np.testing.assert_allclose(shaped.n, cross, rtol=1e-9, atol=1e-12 * np.abs(cross).max())


def test_the_shaped_lqrs_comfort_signals_are_the_cores_seat_and_rotations():
    """On board the shaped LQR makes its comfort signals from the four corners' body
    accelerations (least squares over three body coordinates): on the true accelerations they
    are the core's seat acceleration and the pitch and roll accelerations times 0.40 and 0.63."""
    env = gym.make("MRFullCar-v0", observation="privileged")
    lqr = BodyLQR(env)
    obs, _ = env.reset(seed=4)
    for _ in range(50):
        obs, _, _, _, info = env.step(lqr.predict(obs)[0])
        values = obs * lqr.scales
        signals = lqr.to_signals @ values[lqr.acceleration_columns]
        expected = [info["seat_acceleration"], 0.40 * info["pitch_acceleration"],
                    0.63 * info["roll_acceleration"]]  # fmt: skip
        np.testing.assert_allclose(signals, expected, rtol=1e-9, atol=1e-9)


def test_an_episode_start_restarts_the_weightings_of_that_car_only():
    """The shaped LQR's weighting states: a car flagged by ``episode_start`` starts again from
    rest (as a new controller's), the others keep theirs."""
    env = gym.make_vec("MRFullCar-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       observation="privileged")  # fmt: skip
    lqr = BodyLQR(env)
    obs, _ = env.reset(seed=5)
    for _ in range(30):
        obs, *_ = env.step(lqr.predict(obs)[0])
    values = obs * lqr.scales
    fresh = BodyLQR(env).state(values)
    continued = copy.deepcopy(lqr).state(values)
    restarted = lqr.state(values, episode_start=np.array([True, False]))
    np.testing.assert_array_equal(restarted[0], fresh[0])
    np.testing.assert_array_equal(restarted[1], continued[1])
    assert not np.array_equal(restarted[1], fresh[1])
