"""The inverse damper model: round trips through the compiled force, and the bounds."""

from __future__ import annotations

import numpy as np
import pytest

from mr_suspension_env.dampers import LinearDamper
from mr_suspension_env.engine.inverse import current_for_force
from tests.engine import inverse_oracle


def points(n: int, seed: int = 0):
    """(d, v) inside the ANFIS training ellipse, and currents in range."""
    rng = np.random.default_rng(seed)
    radius, angle = np.sqrt(rng.uniform(0.05, 1.0, n)), rng.uniform(0, 2 * np.pi, n)
    return 0.025 * radius * np.cos(angle), 0.2356 * radius * np.sin(angle), rng.uniform(0, 0.8, n)


@pytest.mark.parametrize("name", ["anfis", "lugre", "linear"])
def test_a_reachable_force_comes_back_within_2_percent(name, anfis, lugre) -> None:
    damper = {"anfis": anfis, "lugre": lugre, "linear": LinearDamper()}[name]
    d, v, current = points(2000)
    state = damper.sliding_state(v, 0.3) if damper.state_size else None  # any present state
    wanted = damper.force(d, v, current, state)
    found = current_for_force(damper, wanted, d, v, state)
    assert np.all((found >= 0.0) & (found <= 0.8))
    reached = damper.force(d, v, found, state)
    np.testing.assert_array_less(np.abs(reached - wanted), 0.02 * np.abs(wanted) + 1e-6)


def test_an_unreachable_force_gives_the_current_of_the_nearest_force(anfis) -> None:
    d, v, _ = points(300, seed=1)
    grid = np.linspace(0.0, 0.8, 161)
    table = anfis.force(d[:, None], v[:, None], grid)  # a brute-force search, 0.005 A apart
    strongest = table[np.arange(d.size), np.abs(table).argmax(axis=1)]
    for wanted in (3.0 * strongest, -np.sign(v) * 5e3):  # too hard; pushing
        found = current_for_force(anfis, wanted, d, v)
        best = np.abs(table - wanted[:, None]).min(axis=1)
        assert np.all(np.abs(anfis.force(d, v, found) - wanted) <= best + 0.005 * np.abs(wanted))
    hard = 3.0 * strongest
    rising = np.diff(table, axis=1) * np.sign(v)[:, None] > 0
    monotone = np.all(rising, axis=1)  # where |force| rises with the current
    assert monotone.sum() > 100
    assert np.all(current_for_force(anfis, hard, d, v)[monotone] == 0.8)


def test_the_linear_inverse_is_the_closed_form() -> None:
    damper = LinearDamper(c_min=2000.0, c_max=10000.0)
    v = np.array([0.1, -0.2, 0.05])
    wanted = np.array([600.0, -1200.0, 300.0])  # c = 6000 N s/m: I = 0.8 (6000 - 2000) / 8000
    np.testing.assert_allclose(current_for_force(damper, wanted, 0.0, v), 0.4, rtol=1e-9)


def test_bad_input_is_refused(anfis) -> None:
    with pytest.raises(ValueError, match="force"):
        current_for_force(anfis, np.nan, 0.0, 0.1)
    with pytest.raises(ValueError, match="broadcast"):
        current_for_force(anfis, np.zeros(3), np.zeros(2), 0.1)


def test_an_unknown_lugre_state_is_the_sliding_state_of_each_candidate_current(lugre) -> None:
    d, v, current = points(1000, seed=2)
    wanted = lugre.force(d, v, current, lugre.sliding_state(v, current))
    found = current_for_force(lugre, wanted, d, v)  # state=None: sliding at every candidate
    reached = lugre.force(d, v, found, lugre.sliding_state(v, found))
    np.testing.assert_array_less(np.abs(reached - wanted), 0.02 * np.abs(wanted) + 1e-6)


@pytest.mark.parametrize("name", ["anfis", "lugre", "linear"])
def test_the_compiled_inverse_gives_the_numpy_algorithms_currents(name, anfis, lugre) -> None:
    """Reachable, too hard and pushing forces, known and unknown LuGre states: the compiled
    kernel and the numpy version of the same algorithm agree to the last bit."""
    damper = {"anfis": anfis, "lugre": lugre, "linear": LinearDamper()}[name]
    rng = np.random.default_rng(4)
    d, v = rng.uniform(-0.03, 0.03, 3000), rng.uniform(-0.4, 0.4, 3000)
    wanted = rng.uniform(-4000.0, 4000.0, 3000)
    states = [None, damper.sliding_state(v, 0.3)] if damper.state_size else [None]
    for state in states:
        np.testing.assert_array_equal(
            current_for_force(damper, wanted, d, v, state),
            inverse_oracle.current_for_force(damper, wanted, d, v, state),
        )
