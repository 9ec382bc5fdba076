"""The nonlinear MPC: one plan over a whole episode is the clairvoyant bound, a one-period plan
is the best constant current for that period, its gradient is the finite difference of its
cost, its closed loop replays in ``gym.make``, its default penalties hold deflection and tyre
load, and what it cannot plan on is refused."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401  (registers the environments)
from mr_suspension_env import controllers
from mr_suspension_env.benchmark import bound
from mr_suspension_env.benchmark.protocol import EVALUATION_SEEDS_FROM
from mr_suspension_env.controllers.base import Readings
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.controllers.nmpc import NMPC
from mr_suspension_env.controllers.road_ahead import RoadMemory, exact_preview
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.sensors import PreviewSpec

ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0}
SEED = EVALUATION_SEEDS_FROM
FIGURES = bound.FIGURES


def _rest(n: NMPC, cars: int = 1) -> np.ndarray:
    return np.zeros((len(n.sos), cars, 2))


def test_one_plan_over_the_whole_episode_is_the_clairvoyant_bound():
    config = make_config(**ROAD, episode_length=2.0, observation="privileged")
    found = bound.optimise(config, [SEED], "comfort")
    ride = bound.Ride(config, [SEED])
    nmpc = NMPC(config, horizon=2.0, replan=2.0, iterations=600, deflection=0.0, preview=False)
    start = np.zeros((1, 5))  # at rest, coil off: a reset
    plan = nmpc.plan(start, ride.road_z, ride.road_v, _rest(nmpc), np.zeros(ride.shape))
    got = ride.figures(plan)
    # the bound holds deflection and tyre load at 0 A's; here, unpenalised, they lie below
    assert np.all(got[:, 1:] < found.passive[:, 1:])
    np.testing.assert_allclose(got, found.figures, rtol=5e-3)


def _situation(config, start_state):
    ride = bound.Ride(config, [SEED])
    return np.array([start_state]), ride.road_z[:, 250:255], ride.road_v[:, 250:255]


def test_a_one_period_plan_is_the_best_constant_current_for_that_period():
    config = make_config(**ROAD, episode_length=1.0, observation="privileged")
    nmpc = NMPC(config, horizon=0.01, replan=0.01, iterations=50, preview=False)
    # mid-ride: the body rising, the wheel falling, the coil at 0.3 A (period 50 of the road)
    start, road_z, road_v = _situation(config, (0.004, 0.15, 0.001, -0.25, 0.3))
    start[0, 2] += road_z[0, 0, 0]  # the wheel and body over the road's height there
    start[0, 0] += road_z[0, 0, 0]
    wk = np.random.default_rng(0).normal(0.0, 0.05, (len(nmpc.sos), 1, 2))
    plan = nmpc.plan(start, road_z, road_v, wk, np.zeros((1, 1)))
    scan = np.linspace(0.0, 0.8, 801)
    costs = [nmpc.cost(nmpc.ride.run(np.array([[c]]), start, road_z, road_v)[0], wk)[0][0]
             for c in scan]  # fmt: skip
    best = scan[int(np.argmin(costs))]
    assert plan[0, 0] == pytest.approx(best, abs=2e-3)
    reached = nmpc.cost(nmpc.ride.run(plan, start, road_z, road_v)[0], wk)[0][0]
    assert reached <= min(costs) * (1 + 1e-6)


def test_the_plan_gradient_is_the_finite_difference_of_its_cost():
    config = make_config(**ROAD, episode_length=1.0, observation="privileged")
    nmpc = NMPC(config, horizon=0.2, replan=0.1, deflection=0.3, tyre_load=0.2, preview=False)
    ride = bound.Ride(config, [SEED])
    start = np.array([[0.01, 0.1, 0.003, -0.2, 0.4]])
    road_z, road_v = ride.road_z[:, 100:200], ride.road_v[:, 100:200]
    start[0, [0, 2]] += road_z[0, 0, 0]
    wk = np.random.default_rng(1).normal(0.0, 0.05, (len(nmpc.sos), 1, 2))
    commands = np.random.default_rng(2).uniform(0.0, 0.8, (1, nmpc.steps))

    def cost(u):
        return nmpc.cost(nmpc.ride.run(u, start, road_z, road_v)[0], wk)[0][0]

    samples, jac = nmpc.ride.run(commands, start, road_z, road_v)
    grad = nmpc.ride.gradient(jac, nmpc.cost(samples, wk)[1])
    step = 1e-5
    for period in (0, 7, 19):
        up, down = commands.copy(), commands.copy()
        up[0, period] += step
        down[0, period] -= step
        numeric = (cost(up) - cost(down)) / (2 * step)
        # the stage derivatives are forward differences: agreement to 0.1 %, not to rounding
        assert grad[0, period] == pytest.approx(numeric, rel=1e-3, abs=1e-9)


def test_the_exact_preview_is_the_road_the_engine_drives():
    env = gym.make("MRQuarterCar-v0", observation="privileged",
                   preview=exact_preview(0.25), **ROAD, episode_length=1.0)  # fmt: skip
    nmpc = NMPC(env, horizon=0.25, memory=False)  # this look's readings alone
    obs, _ = env.reset(seed=SEED)
    k = 30
    for _ in range(k):
        obs, *_ = env.step(np.array([-1.0], dtype=np.float32))
    x = Readings(obs[None], nmpc.names, nmpc.scales)
    _, road_z, road_v = nmpc.situation(x, np.array([0]))
    ride = bound.Ride(make_config(**ROAD, episode_length=1.0), [SEED])
    steps = nmpc.steps * nmpc.ride.substeps
    engine_z = ride.road_z[:, 5 * k : 5 * k + steps]
    # a reading at every stage time: the spline passes through the engine's road there
    np.testing.assert_allclose(road_z, engine_z, rtol=0, atol=1e-12)
    # the road's velocity (the spline's slope, not the road's) reaches the car through tyre
    # damping only, which the default car has none of
    assert env.unwrapped.config.vehicle.tyre_damping == 0.0
    assert road_v.shape == road_z.shape


def test_the_road_memory_averages_every_reading_of_a_point():
    spec = PreviewSpec()  # 21 readings over 0.5 s, every 25 ms, 1 mm of noise
    cars, period = 2000, 0.01
    memory = RoadMemory(spec, period, cars)
    assert memory.spacing == pytest.approx(0.005)  # gcd(10 ms, 25 ms)
    rng = np.random.default_rng(5)

    def road(t):
        return 0.01 * np.sin(2 * np.pi * 1.3 * t) + 0.003 * np.cos(2 * np.pi * 7.0 * t)

    k = 60
    for step in range(k + 1):
        t = np.full(cars, step * period)
        memory.add(t, road(t[:, None] + spec.times) + spec.noise * rng.normal(size=(cars, 21)))
    # the point under the wheel now, t = 0.6 s, was read once at each look whose reading j lay
    # there: j * 25 ms = 0.6 s - look * 10 ms, for j = 0, 2, ..., 20 (11 readings)
    now = np.full(cars, k * period)
    slot = round(k * period / memory.spacing) % memory.nodes
    assert np.all(memory._count[:, slot] == 11)
    ahead = np.array([[0.0, 0.0025, 0.005], [0.1, 0.1, 0.1]])
    z, _ = memory.road(np.arange(cars), now, ahead)
    error = z[:, 0, 0] - road(k * period)
    assert np.std(error) == pytest.approx(spec.noise / np.sqrt(11), rel=0.1)
    assert abs(np.mean(error)) < 4 * spec.noise / np.sqrt(11 * cars)


def test_the_privileged_closed_loop_replays_in_gym_make():
    kwargs = {**ROAD, "episode_length": 1.0}
    env = gym.make("MRQuarterCar-v0", observation="privileged",
                   preview=exact_preview(0.4), **kwargs)  # fmt: skip
    nmpc = NMPC(env)
    obs, _ = env.reset(seed=SEED)
    actions, done = [], False
    while not done:
        action, _ = nmpc.predict(obs)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    replay = gym.make("MRQuarterCar-v0", **kwargs)
    replay.reset(seed=SEED)
    for action in actions:
        *_, last = replay.step(action)
    for figure in FIGURES:
        assert last["episode_metrics"][figure] == info["episode_metrics"][figure]
    assert info["episode_metrics"]["weighted_rms"] < 0.97 * _constant(0.0, SEED, 1.0)


def _constant(current: float, seed: int, length: float) -> float:
    env = gym.make("MRQuarterCar-v0", **ROAD, episode_length=length, action_mode="physical")
    env.reset(seed=seed)
    done = False
    while not done:
        *_, terminated, truncated, info = env.step(np.array([current], dtype=np.float32))
        done = terminated or truncated
    return info["episode_metrics"]["weighted_rms"]


def test_the_default_penalties_hold_deflection_and_tyre_load():
    seeds = [SEED, SEED + 1]
    policies = [
        Policy("0 A", lambda env: controllers.Constant(env, 0.0)),
        Policy("nmpc-preview", lambda env: NMPC(env)),
    ]
    metrics = run_policies(policies, seeds, preview=True, **ROAD, episode_length=5.0)[0]
    ratio = {f: metrics["nmpc-preview"][f] / metrics["0 A"][f] for f in FIGURES}
    assert np.all(ratio["weighted_rms"] < 0.99)
    assert np.all(ratio["deflection_rms"] <= 1.0)
    assert np.all(ratio["dynamic_tyre_load_rms"] <= 1.0)


def _commands(seeds, restart_at=None):
    """Each car's commands [A] (steps, cars) of the NMPC driving one car per seed; with
    ``restart_at``, every car's episode starts again at that step (a reset to the same seed)."""
    from mr_suspension_env.envs import VECTOR_ENVS

    # the true state: the Kalman estimate of a car differs in its last bits with the batch's
    # size (numpy's matrix products), which the plan's iterations would carry further
    env = VECTOR_ENVS["quarter"](len(seeds), observation="privileged", preview=True, **ROAD,
                                 episode_length=0.6, action_mode="physical")  # fmt: skip
    nmpc = NMPC(env)
    obs, _ = env.reset(seed=seeds)
    out = []
    for step in range(60):
        start = None
        if step == restart_at:
            obs, _ = env.reset(seed=seeds)
            start = np.ones(len(seeds), dtype=bool)
        action, _ = nmpc.predict(obs, episode_start=start)
        out.append(action[:, 0])
        obs, *_ = env.step(action)
    return np.array(out)


def test_a_cars_plan_is_its_own_whatever_its_batch_and_a_restart_starts_afresh():
    alone = _commands([SEED + 1])
    batch = _commands([SEED, SEED + 1, SEED + 2])
    np.testing.assert_array_equal(batch[:, 1], alone[:, 0])
    # restarted at step 30 on the same road: the first 30 commands again, exactly
    restarted = _commands([SEED + 1], restart_at=30)
    np.testing.assert_array_equal(restarted[30:], alone[:30])


def test_a_policy_sensor_of_its_own_keeps_the_roads():
    seeds = [SEED, SEED + 1]
    policies = [
        Policy("0 A", lambda env: controllers.Constant(env, 0.0), observation="privileged"),
        Policy("0 A, exact preview", lambda env: controllers.Constant(env, 0.0),
               observation="privileged", env_kwargs={"preview": exact_preview(0.4)}),
    ]  # fmt: skip
    metrics = run_policies(policies, seeds, preview=True, **ROAD, episode_length=0.5)[0]
    for figure in FIGURES:
        np.testing.assert_array_equal(metrics["0 A"][figure], metrics["0 A, exact preview"][figure])
    with pytest.raises(ValueError, match="not \\['road'\\]"):
        Policy("bad", lambda env: None, env_kwargs={"road": "flat"})


def test_the_exact_preview_reads_every_stage_and_says_what_it_takes():
    spec = exact_preview(0.4)
    assert spec.points == 401 and spec.noise == 0.0 and spec.horizon == pytest.approx(0.4)
    with pytest.raises(ValueError, match=r"a horizon from 0\.001 to 0\.999 s"):
        exact_preview(1.5)
    with pytest.raises(ValueError, match="horizon must be a finite time"):
        exact_preview(float("nan"))


def test_what_the_nmpc_cannot_plan_on_is_refused():
    with pytest.raises(ValueError, match="without internal states"):
        NMPC(make_config(damper="lugre", observation="kalman"), preview=False)
    with pytest.raises(ValueError, match="preview=True"):
        NMPC(make_config(observation="kalman"))
    with pytest.raises(ValueError, match="needs"):
        NMPC(make_config(observation="sensors"), preview=False)
    config = make_config(observation="kalman")
    with pytest.raises(ValueError, match="horizon must be at least"):
        NMPC(config, horizon=0.001, preview=False)
    with pytest.raises(ValueError, match="replan must lie between"):
        NMPC(config, horizon=0.1, replan=0.2, preview=False)
    with pytest.raises(ValueError, match="iterations"):
        NMPC(config, iterations=0, preview=False)
    with pytest.raises(ValueError, match="deflection must be"):
        NMPC(config, deflection=float("nan"), preview=False)
    with pytest.raises(ValueError, match="horizon must be a finite time"):
        NMPC(config, horizon="long", preview=False)
    with pytest.raises(ValueError, match="memory must be True or False"):
        NMPC(config, memory="yes", preview=False)
    fine = PreviewSpec(horizon=0.04, points=1000)  # readings 0.04 ms apart
    with pytest.raises(ValueError, match=r"at least 0\.0001 s apart"):
        RoadMemory(fine, 0.01, 1)
    memory = RoadMemory(PreviewSpec(), 0.01, 1)
    with pytest.raises(ValueError, match="holds 0 reading"):
        memory.road(np.array([0]), np.zeros(1), np.zeros((1, 3)))
    assert NMPC(config, horizon=0.405, preview=False).parameters()["horizon"] == 0.4
    # left out, the horizon and re-planning are those tuned with or without preview
    held = NMPC(config, preview=False).parameters()
    assert (held["horizon"], held["replan"]) == (0.15, 0.05)
    seen = NMPC(make_config(observation="kalman", preview=True)).parameters()
    assert (seen["horizon"], seen["replan"]) == (0.4, 0.1)
