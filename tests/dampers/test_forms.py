"""Each damper's numpy interface and its compiled kernel form give the same force: the formulas
are written once and run both ways. The ANFIS's compiled force (which its numpy interface
runs) is checked against an independent numpy statement of its domain strategy
(``tests/dampers/anfis_oracle.py``)."""

from __future__ import annotations

import json
from importlib.resources import files

import numpy as np
import pytest

from mr_suspension_env.dampers import AnfisDamper, LinearDamper, LuGreDamper
from mr_suspension_env.dampers.anfis_form import HEAD, HEAD_SIZE
from mr_suspension_env.dampers.base import pack_record
from mr_suspension_env.dampers.forms import compiled_form
from mr_suspension_env.dampers.lugre import LUGRE, LUGRE_SIZE, SCRATCH, SCRATCH_SIZE
from mr_suspension_env.engine.inverse import CompiledForce
from tests.dampers import anfis_oracle


def motion(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Displacements [m], velocities [m/s] and currents [A] well past the training ring, with
    rest, the ellipses' axes and the current range's ends among them."""
    rng = np.random.default_rng(seed)
    d = np.r_[rng.uniform(-0.1, 0.1, n), rng.normal(0.0, 0.02, n), 0.0, 0.025, -0.025, 0.0, 0.0]
    v = np.r_[rng.uniform(-2.0, 2.0, n), rng.normal(0.0, 0.2, n), 0.0, 0.0, 0.0, 0.2356, -0.2356]
    i = np.r_[rng.uniform(0.0, 0.8, 2 * n), 0.0, 0.8, 0.4, 0.0, 0.8]
    return d, v, i


def compiled(damper, d, v, i, state=None) -> np.ndarray:
    """The force [N] of the kernels' ``forces`` entry point (what the inverse model calls)."""
    return CompiledForce(damper)(d, v, np.ascontiguousarray(i[:, None]), state)[:, 0]


def network_file() -> dict:
    return json.loads((files("mr_suspension_env.dampers") / "data/anfis_paper.json").read_text())


def small_network() -> AnfisDamper:
    """A 3-input network of MF counts (3, 4, 2): the form's run-time sizes, not the published."""
    data = network_file()
    rng = np.random.default_rng(3)
    for item, size in zip(data["inputs"], (3, 4, 2), strict=True):
        item["center"] = list(np.linspace(min(item["center"]), max(item["center"]), size))
        item["sigma"] = [float(np.mean(item["sigma"]) * 5 / size)] * size
    data["consequents"] = rng.normal(0.0, 0.1, (24, 4)).tolist()
    return AnfisDamper.from_dict(data, post_yield_damping=5e3)


def narrow_network() -> AnfisDamper:
    """Displacement MFs so narrow that points lie hundreds of widths from every centre."""
    data = network_file()
    data["inputs"][0]["sigma"] = [0.2] * len(data["inputs"][0]["sigma"])  # mm, 13 mm apart
    return AnfisDamper.from_dict(data)


# ------------------------------------------------------------- numpy interface = compiled
def test_lugre_numpy_force_equals_the_compiled_force(lugre: LuGreDamper) -> None:
    d, v, i = motion(5000)
    z_max = 1e-3 / lugre.parameters(i)["a0"]  # m, the invariant set |z| <= 1/a0
    z = (z_max * np.random.default_rng(1).uniform(-1.0, 1.0, d.size))[:, None]
    np.testing.assert_allclose(lugre.force(d, v, i, z), compiled(lugre, d, v, i, z), rtol=1e-12)


def test_lugre_as_printed_numpy_force_equals_the_compiled_force() -> None:
    paper = LuGreDamper.from_paper()
    d, v, i = motion(2000, seed=2)
    z = np.random.default_rng(3).uniform(-0.03, 0.03, (d.size, 1))
    np.testing.assert_allclose(paper.force(d, v, i, z), compiled(paper, d, v, i, z), rtol=1e-12)


@pytest.mark.parametrize(("c_min", "c_max"), [(8330.0, 25500.0), (2000.0, None)])
def test_linear_numpy_force_equals_the_compiled_force(c_min, c_max) -> None:
    damper = LinearDamper(c_min, c_max)
    d, v, i = motion(2000)
    np.testing.assert_allclose(damper.force(d, v, i), compiled(damper, d, v, i), rtol=1e-12)


@pytest.mark.parametrize("which", ["published", "small", "narrow"])
def test_anfis_numpy_force_is_the_kernels_force(anfis: AnfisDamper, which: str) -> None:
    damper = {"published": anfis, "small": small_network(), "narrow": narrow_network()}[which]
    d, v, i = motion(3000)
    np.testing.assert_array_equal(damper.force(d, v, i), compiled(damper, d, v, i))


# --------------------------------------------------------------- the ANFIS against the oracle
@pytest.mark.parametrize("which", ["published", "small", "narrow"])
def test_anfis_compiled_force_equals_the_numpy_domain_strategy(anfis, which) -> None:
    damper = {"published": anfis, "small": small_network(), "narrow": narrow_network()}[which]
    d, v, i = motion(5000, seed=4)
    oracle = anfis_oracle.force(damper, d, v, i)
    np.testing.assert_allclose(damper.force(d, v, i), oracle, rtol=1e-9, atol=1e-6)


def test_anfis_compiled_force_on_a_broadcast_grid(anfis: AnfisDamper) -> None:
    d = np.linspace(-0.06, 0.06, 41)[:, None, None]
    v = np.linspace(-0.6, 0.6, 43)[None, :, None]
    i = np.linspace(0.0, 0.8, 5)
    force = anfis.force(d, v, i)
    assert force.shape == (41, 43, 5)
    np.testing.assert_allclose(force, anfis_oracle.force(anfis, d, v, i), rtol=1e-9, atol=1e-6)


def test_anfis_domain_excess_equals_the_oracle(anfis: AnfisDamper) -> None:
    d, v, _ = motion(5000, seed=5)
    np.testing.assert_allclose(
        anfis.domain_excess(d, v), anfis_oracle.excess(anfis, d, v), rtol=1e-12, atol=1e-15
    )
    rho_out = anfis_oracle.radii(anfis, d, v)[1]
    far = np.abs(rho_out - 1.0) > 1e-12  # off the outer ellipse by more than rounding
    np.testing.assert_array_equal(anfis.outside_domain(d, v)[far], rho_out[far] > 1.0)


# --------------------------------------------------------------------------- named records
def test_lugre_block_holds_each_cubic_at_its_named_offset(lugre: LuGreDamper) -> None:
    params, scratch = compiled_form(lugre).pack(lugre)
    assert (params.size, scratch) == (LUGRE_SIZE, SCRATCH_SIZE) == (20, 5)
    for name in ("A", "B", "C", "alpha", "a0"):
        at = getattr(LUGRE, name)
        np.testing.assert_array_equal(params[at : at + 4], lugre.polynomials[name])


def test_anfis_head_holds_the_sizes_and_the_domain_by_name(anfis: AnfisDamper) -> None:
    params, _ = compiled_form(anfis).pack(anfis)
    sizes = [params[HEAD.n_displacement], params[HEAD.n_velocity], params[HEAD.n_current]]
    assert sizes == [5, 6, 3]
    dom = anfis.domain
    assert params[HEAD.inv_amplitude] == 1.0 / dom.amplitude
    assert params[HEAD.inv_velocity_inner] == 1.0 / dom.velocity_inner
    assert params[HEAD.inv_velocity_outer] == 1.0 / dom.velocity_outer
    assert params[HEAD.velocity_outer] == dom.velocity_outer
    assert params[HEAD.post_yield_damping] == anfis.post_yield_damping
    # then the MFs: the displacement's centres first
    centres = anfis.network.inputs[0].center
    np.testing.assert_array_equal(params[HEAD_SIZE : HEAD_SIZE + 5], centres)


def test_pack_record_refuses_missing_or_unknown_fields() -> None:
    with pytest.raises(ValueError, match=r"LuGreScratch has the fields"):
        pack_record(SCRATCH, SCRATCH_SIZE, A=1.0)
    with pytest.raises(ValueError, match=r"got \['A', 'B', 'C', 'a0', 'alpha', 'beta'\]"):
        pack_record(SCRATCH, SCRATCH_SIZE, A=1, B=2, C=3, alpha=4, a0=5, beta=6)


def test_a_kernel_form_must_define_every_function() -> None:
    """A module lacking the form's functions is refused, naming them (here all but pack)."""
    from mr_suspension_env.dampers import register_compiled_form

    class Custom(LinearDamper):
        pass

    with pytest.raises(TypeError, match=r"\['prepare', 'sliding', 'stiffness'\]"):
        register_compiled_form(Custom, "tests.dampers.half_form")
