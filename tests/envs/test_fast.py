"""The compiled core equals the numpy reference (issue 5: fast paths are tested to 1e-9)."""

from __future__ import annotations

import json
import math
from importlib.resources import files

import numpy as np
import pytest
from gymnasium.utils import seeding

from mr_suspension_env.dampers import AnfisDamper, LinearDamper
from mr_suspension_env.envs import fast
from mr_suspension_env.envs.core import QuarterCarBatch
from mr_suspension_env.envs.spec import make_config

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")


def run(backend: str, n: int = 4, steps: int = 300, **kwargs):
    """n cars from seeds 0..n-1 under the same random actions (some out of range)."""
    if kwargs.get("road", "iso8608").startswith("iso8608"):
        kwargs.setdefault("road_class", "D")
    config = make_config(**kwargs)
    batch = QuarterCarBatch(config, n, backend=backend)
    for i in range(n):
        batch.reset(i, seeding.np_random(i)[0])
    rng = np.random.default_rng(0)
    outputs = [batch.step(rng.uniform(-1.1, 1.1, n)).copy() for _ in range(steps)]
    return batch, np.array(outputs)


def assert_same(compiled: QuarterCarBatch, reference: QuarterCarBatch, outputs) -> None:
    assert compiled.compiled and not reference.compiled
    integrated = np.r_[0 : fast.CACHE, fast.DAMPER : reference.state.shape[1]]  # not the cache
    np.testing.assert_allclose(
        compiled.state[:, integrated], reference.state[:, integrated], rtol=1e-9, atol=1e-12
    )
    np.testing.assert_array_equal(compiled.keys, reference.keys)
    np.testing.assert_allclose(outputs[0], outputs[1], rtol=1e-9, atol=1e-9)
    for i in range(reference.n):
        m_ref, m_fast = reference.metrics.result(i), compiled.metrics.result(i)
        for key, value in m_ref.items():
            if isinstance(value, str):
                assert m_fast[key] == value
            else:
                assert m_fast[key] == pytest.approx(value, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
def test_compiled_step_equals_the_numpy_reference(damper: str) -> None:
    """State, road window, metrics and every output (observation, reward, terms, info)."""
    reference, ref_out = run("numpy", damper=damper)
    compiled, fast_out = run("fast", damper=damper)
    assert_same(compiled, reference, (fast_out, ref_out))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"observation": "full", "action_mode": "physical", "reward_weights": {"energy": 0.3}},
        {"road": "bump", "speed": 10.0, "road_kwargs": {"start": 1.0}},
        {"road": "pothole", "speed": 12.0, "road_kwargs": {"start": 0.5}},
        {"road": "sine", "road_kwargs": {"amplitude": 0.01, "frequency": 3.0}},
        {"road": "chirp", "road_kwargs": {"duration": 1.0}},
        {"road": "flat"},
        {"road": "profile", "road_kwargs": {"distance": [0, 5, 30], "elevation": [0, 0.02, 0]}},
        {"road": "iso8608_harmonic", "speed": 15.0},
        {"n": 1},  # the serial kernel
    ],
    ids=[
        "full-physical-energy",
        "bump",
        "pothole",
        "sine",
        "chirp",
        "flat",
        "profile",
        "harmonic",
        "single",
    ],
)
def test_compiled_step_equals_the_reference_in_other_modes(kwargs) -> None:
    n = kwargs.pop("n", 4)
    reference, ref_out = run("numpy", n=n, steps=150, **kwargs)
    compiled, fast_out = run("fast", n=n, steps=150, **kwargs)
    assert_same(compiled, reference, (fast_out, ref_out))


@pytest.mark.parametrize("damper", ["anfis", "lugre"])
def test_a_period_reusing_the_last_evaluation_equals_one_that_recomputes_it(damper: str) -> None:
    """The kernels take a period's first evaluation from the previous period's last (the state
    cache); the same period with the cache cleared recomputes it and gives the same bits, and
    a state changed from outside is recomputed, not served from the cache."""
    cached, _ = run("fast", n=3, steps=40, damper=damper)
    fresh = QuarterCarBatch(cached.config, 3)
    fresh.state[:], fresh.keys[:], fresh._work[:] = cached.state, cached.keys, cached._work
    fresh.state[:, fast.CACHE] = 0.0
    actions = np.array([-0.7, 0.2, 1.0])
    np.testing.assert_array_equal(cached.step(actions), fresh.step(actions))
    np.testing.assert_array_equal(cached.state, fresh.state)

    reference, _ = run("numpy", n=3, steps=40, damper=damper)
    reference.step(actions)
    for batch in (cached, reference):
        batch.state[:, 1] += 0.05  # the body pushed up from outside
    outputs = [(cached.step(actions).copy(), reference.step(actions).copy()) for _ in range(5)]
    assert_same(cached, reference, np.array(outputs).transpose(1, 0, 2, 3))


def test_trained_network_sizes_and_other_models_are_handled() -> None:
    """A 3-input ANFIS of other MF counts runs compiled (the counts read at run time, not the
    published network's constants) and equals numpy; a user's DamperModel falls back to numpy."""
    data = json.loads((files("mr_suspension_env.dampers") / "data/anfis_paper.json").read_text())
    rng = np.random.default_rng(3)
    for spec, size in zip(data["inputs"], (3, 4, 2), strict=True):
        lo, hi = min(spec["center"]), max(spec["center"])
        spec["center"] = list(np.linspace(lo, hi, size))
        spec["sigma"] = [float(np.mean(spec["sigma"]) * (5 / size))] * size
    data["consequents"] = (rng.normal(0, 0.1, (3 * 4 * 2, 4))).tolist()
    small = AnfisDamper.from_dict(data)
    reference, ref_out = run("numpy", damper=small, steps=100)
    compiled, fast_out = run("fast", damper=small, steps=100)
    assert_same(compiled, reference, (fast_out, ref_out))

    class Custom(LinearDamper):
        pass

    reference, ref_out = run("numpy", damper=Custom(), steps=50)
    fallback, fall_out = run("fast", damper=Custom(), steps=50)
    assert not fallback.compiled
    np.testing.assert_array_equal(fallback.state, reference.state)
    np.testing.assert_array_equal(fall_out, ref_out)


def test_narrow_memberships_take_the_shifted_exponentials() -> None:
    """MFs so narrow that some input values are hundreds of widths from every centre: the
    pack detects it (fast.MIN_COVER) and the kernel subtracts each input's largest exponent
    first, as the numpy model does; both paths still agree."""
    data = json.loads((files("mr_suspension_env.dampers") / "data/anfis_paper.json").read_text())
    data["inputs"][0]["sigma"] = [0.2] * len(data["inputs"][0]["sigma"])  # mm, centres 13 apart
    narrow = AnfisDamper.from_dict(data)
    _, packed = fast.pack(make_config(damper=narrow), np.zeros((0, 6)))
    assert packed[fast.DAMPER_PARAMS + fast.ANFIS_SHIFT] == 1.0
    _, published = fast.pack(make_config(), np.zeros((0, 6)))
    assert published[fast.DAMPER_PARAMS + fast.ANFIS_SHIFT] == 0.0
    # forces at random points against the numpy model (a trajectory would not do: the rule
    # switch between two such MFs is so steep that rounding differences passed 1e-9 within
    # half a second of driving)
    numba = pytest.importorskip("numba")

    @numba.njit
    def forces(p, xd, vd, current):
        sc = np.empty(int(p[fast.SCRATCH]))
        out = np.empty(xd.size)
        for k in range(xd.size):
            fast._anfis_prepare(p, sc, current[k])
            out[k] = fast._anfis(p, sc, xd[k], vd[k], 0.0)[0]
        return out

    rng = np.random.default_rng(5)
    xd, vd = rng.uniform(-0.04, 0.04, 2000), rng.uniform(-0.4, 0.4, 2000)
    current = rng.uniform(0.0, 0.8, 2000)
    expected = narrow.force(xd, vd, current)
    np.testing.assert_allclose(forces(packed, xd, vd, current), expected, rtol=1e-9, atol=1e-6)


def test_vectorised_exponential_equals_libm() -> None:
    """fast._exp_lanes against math.exp (glibc) over the kernel's range [-708, 0]."""
    numba = pytest.importorskip("numba")

    @numba.njit
    def exp_lanes(x):
        y = x.copy()
        fast._exp_lanes(y, y.size)
        return y

    x = np.concatenate([-np.geomspace(1e-12, 708.0, 200_001), [0.0, -1e-300]])
    expected = np.array([math.exp(v) for v in x])
    np.testing.assert_allclose(exp_lanes(x), expected, rtol=3e-14, atol=0)
    assert exp_lanes(np.array([-800.0]))[0] == pytest.approx(math.exp(-708.0), rel=1e-13)


def test_bad_actions_raise_before_anything_moves() -> None:
    batch, _ = run("fast", n=2, steps=3)
    before = batch.state.copy()
    with pytest.raises(ValueError, match="actions must be finite"):
        batch.step(np.array([0.1, np.nan]))
    with pytest.raises(ValueError, match=r"expected 2 action value\(s\), shape \(2, 1\)"):
        batch.step(np.zeros(3))
    np.testing.assert_array_equal(batch.state, before)


def test_unknown_backend_is_refused() -> None:
    with pytest.raises(ValueError, match="backend must be 'fast' or 'numpy'"):
        QuarterCarBatch(make_config(), 1, backend="gpu")


def test_core_road_equals_the_road_object() -> None:
    """The filter road generated inside the core, node by node, equals ISO8608Road.profile
    (scipy.signal.lfilter over the whole realisation)."""
    config = make_config(road_class="E", speed=15.0)
    batch = QuarterCarBatch(config, 2, backend="numpy")
    batch.reset(0, np.random.default_rng(5))
    batch.reset(1, np.random.default_rng(6))  # the road object now holds car 1's key
    times = np.sort(np.random.default_rng(0).uniform(0, 30, size=(2, 500)), axis=1)
    z, v = np.empty(times.shape), np.empty(times.shape)
    fast.sample_road(batch.packed, batch.state, batch.keys, times, z, v)
    road = config.road
    np.testing.assert_allclose(z[1], road.elevation(times[1]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(v[1], road.velocity(times[1]), rtol=1e-9, atol=1e-12)
    assert not np.allclose(z[0], z[1])


def test_stored_harmonic_roads_equal_the_road_itself() -> None:
    """RoadBatch's compiled row-wise Hermite interpolation of float32 harmonic realisations
    against the road's own float64 interpolation."""
    from mr_suspension_env.envs.core import RoadBatch
    from mr_suspension_env.roads import HarmonicISO8608Road

    road = HarmonicISO8608Road("D", speed=15.0, length=400.0)
    batch = RoadBatch(road, 2)
    batch.reset(0, np.random.default_rng(5))
    batch.reset(1, np.random.default_rng(6))
    t = np.random.default_rng(0).uniform(0, 25, size=(2, 300))
    z, v = batch.sample(t)
    road.reset(np.random.default_rng(6))  # the road object now holds car 1's realisation
    scale = np.abs(road.grid[0]).max()
    np.testing.assert_allclose(z[1], road.elevation(t[1]), rtol=0, atol=1e-6 * scale)
    # the slope comes partly from float32 elevation differences over 2.5 cm: 1e-5 relative
    np.testing.assert_allclose(v[1], road.velocity(t[1]), rtol=0, atol=1e-5 * np.abs(v).max())
