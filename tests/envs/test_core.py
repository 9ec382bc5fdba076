"""The compiled core: its outputs equal the numpy reference period it replaced, its tables
drive what it reports, and its cache follows the sources it compiles."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils import seeding

from mr_suspension_env.dampers import AnfisDamper, LinearDamper
from mr_suspension_env.engine import kernels, outputs
from mr_suspension_env.envs import spec
from mr_suspension_env.envs.batch import QuarterCarBatch
from mr_suspension_env.envs.spec import make_config
from tests.dampers import anfis_oracle

#: Outputs of a numpy reference period (the physics restated in numpy independently of the
#: compiled core, held equal to it to 1e-9): 3 cars from seeds 0, 1, 2 for 150 steps under the
#: same random actions (uniform in [-1.1, 1.1], some clipped), ISO roads of class D.
REFERENCE = np.load(Path(__file__).parent / "data" / "reference_period.npz")


def small_network() -> AnfisDamper:
    """A 3-input ANFIS of MF counts (3, 4, 2), not the published network's (5, 6, 3)."""
    data = json.loads((files("mr_suspension_env.dampers") / "data/anfis_paper.json").read_text())
    rng = np.random.default_rng(3)
    for item, size in zip(data["inputs"], (3, 4, 2), strict=True):
        lo, hi = min(item["center"]), max(item["center"])
        item["center"] = list(np.linspace(lo, hi, size))
        item["sigma"] = [float(np.mean(item["sigma"]) * (5 / size))] * size
    data["consequents"] = (rng.normal(0, 0.1, (3 * 4 * 2, 4))).tolist()
    return AnfisDamper.from_dict(data)


CASES = {
    "anfis": {"damper": "anfis"},
    "linear": {"damper": "linear"},
    "lugre": {"damper": "lugre"},
    "full-physical-energy": {
        "observation": "full",
        "action_mode": "physical",
        "reward_weights": {"energy": 0.3},
    },
    "bump": {"road": "bump", "speed": 10.0, "road_kwargs": {"start": 1.0}},
    "pothole": {"road": "pothole", "speed": 12.0, "road_kwargs": {"start": 0.5}},
    "sine": {"road": "sine", "road_kwargs": {"amplitude": 0.01, "frequency": 3.0}},
    "chirp": {"road": "chirp", "road_kwargs": {"duration": 1.0}},
    "flat": {"road": "flat"},
    "profile": {
        "road": "profile",
        "road_kwargs": {"distance": [0, 5, 30], "elevation": [0, 0.02, 0]},
    },
    "harmonic": {"road": "iso8608_harmonic", "speed": 15.0},
    "lugre-bump": {"damper": "lugre", "road": "bump", "speed": 10.0, "road_kwargs": {"start": 1.0}},
    "small-network": {"damper": "small"},
}


def run(kwargs: dict, n: int = 3, steps: int = 150) -> tuple[QuarterCarBatch, np.ndarray]:
    kwargs = dict(kwargs)
    if kwargs.get("damper") == "small":
        kwargs["damper"] = small_network()
        # random consequents: the network injects energy, and making an environment says so
        with pytest.warns(UserWarning, match="passivity margin is -"):
            make_config(damper=kwargs["damper"])
    if kwargs.get("road", "iso8608").startswith("iso8608"):
        kwargs.setdefault("road_class", "D")
    kwargs.setdefault("vehicle", "compact")  # the vehicle the reference was recorded on
    kwargs.setdefault("sensor_noise", False)  # and with exact sensors
    batch = QuarterCarBatch(make_config(**kwargs), n)
    for i in range(n):
        batch.reset(i, seeding.np_random(i)[0])
    actions = np.random.default_rng(0).uniform(-1.1, 1.1, (steps, n))
    return batch, np.array([batch.step(a).copy() for a in actions])


#: The reward table the reference was recorded with (comfort was the unweighted body
#: acceleration then; the default is now its Wk-weighted form).
REFERENCE_REWARDS = {
    "comfort": spec.RewardTerm(1.0, "body_acceleration", 2.0),
    "rattle": spec.RewardTerm(0.5, "suspension_deflection", 0.02),
    "road_holding": spec.RewardTerm(0.5, "dynamic_tyre_load", 0.3),
    "energy": spec.REWARD_TERMS["energy"],
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_core_reproduces_the_numpy_reference_period(case: str, monkeypatch) -> None:
    """Every observation, reward, reward term, info value and episode metric to 1e-9 (the
    LuGre cases to 1 %, see close), with the reward table of the reference.

    The LuGre cases were recorded one car per batch (the reference refined a period's steps
    for the whole batch when any car needed it; the core refines each car's own): the vector
    environment now equals single environments for every damper.
    """
    monkeypatch.setattr(outputs, "REWARD_TERMS", REFERENCE_REWARDS)
    monkeypatch.setattr(spec, "REWARD_TERMS", REFERENCE_REWARDS)
    batch, out = run(CASES[case])
    layout = batch.layout
    expect = {
        key.split("/", 1)[1]: REFERENCE[key] for key in REFERENCE if key.startswith(f"{case}/")
    }

    def close(got: np.ndarray, want: np.ndarray, name: str) -> None:
        if case.startswith("lugre"):
            # the reference chose the LuGre refinement once per period, the core chooses it
            # at every nominal step: two converged integrations that agree sample
            # by sample to 1 % (0.2 % of the RMS near zero); the RMS figures of a 20 s run
            # agree with a 10 times finer step to 0.04 % (test_convergence)
            scale = float(np.sqrt(np.mean(np.asarray(want, dtype=float) ** 2)))
            np.testing.assert_allclose(got, want, rtol=1e-2, atol=2e-3 * scale + 1e-12,
                                       err_msg=name)  # fmt: skip
        else:
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9, err_msg=name)

    def check(name: str, got: np.ndarray) -> None:
        close(got, expect[name], name)

    observation = out[..., layout.observation]
    if batch.config.observation == "sensors":
        # the reference read the true suspension velocity; the height sensor's rate is the
        # difference of its readings over the period (the first from rest, at 0)
        deflection = np.concatenate([np.zeros((1, batch.n)), expect["observation"][:, :, 2]])
        rate = np.diff(deflection, axis=0) * 0.05 / 0.01 / 0.5  # scales 0.05 m and 0.5 m/s
        close(observation[..., 3], rate, "height sensor rate")
        observation = np.delete(observation, 3, axis=-1)
        expect["observation"] = np.delete(expect["observation"], 3, axis=-1)
    check("observation", observation)
    check("reward", out[..., layout.reward])
    for k, name in enumerate(layout.term_names):
        check(f"reward_terms/{name}", out[..., layout.terms][..., k])
    for k, name in enumerate(layout.info_names):
        check(f"info/{name}", out[..., layout.info][..., k])
    results = [batch.metrics.result(i) for i in range(batch.n)]
    for key in results[0]:
        if not isinstance(results[0][key], str):
            check(f"metrics/{key}", np.array([r[key] for r in results]))


def test_the_comfort_reward_is_the_wk_weighted_acceleration_of_the_metrics() -> None:
    """The comfort term samples the Wk filter's output through its own path (the quantity
    ``weighted_body_acceleration``); over an episode its mean equals the square of the
    episode metrics' Wk-weighted RMS (ISO 2631-1 a_w), the unweighted term's the square of
    the plain RMS."""
    config = make_config(sensor_noise=False, episode_length=2.0,
                         reward_weights={"comfort_unweighted": 1.0})  # fmt: skip
    batch = QuarterCarBatch(config, 2)
    for i in range(2):
        batch.reset(i, seeding.np_random(10 + i)[0])
    actions = np.random.default_rng(1).uniform(-1, 1, (config.max_steps, 2))
    out = np.array([batch.step(a).copy() for a in actions])
    terms = out[..., batch.layout.terms]
    names = batch.layout.term_names
    weighted = -terms[..., names.index("comfort")].mean(axis=0)
    plain = -terms[..., names.index("comfort_unweighted")].mean(axis=0)
    for car in range(2):
        metrics = batch.metrics.result(car)
        assert weighted[car] == pytest.approx(metrics["weighted_rms"] ** 2, rel=1e-9)
        assert plain[car] == pytest.approx(metrics["body_acceleration_rms"] ** 2, rel=1e-9)


def test_a_reward_term_and_an_observation_mode_added_at_run_time(monkeypatch) -> None:
    """The tables of envs.spec drive the compiled step: a new observation mode and a new
    reward term, added to the tables only, are reported by the same kernel."""
    monkeypatch.setitem(
        spec.OBSERVATIONS,
        "mixed",
        (("body_velocity", "m/s", 0.5), ("wheel_acceleration", "m/s^2", 10.0), ("time", "s", 1.0)),
    )
    monkeypatch.setitem(spec.REWARD_TERMS, "hop", spec.RewardTerm(0.25, "wheel_acceleration", 10.0))
    plain, plain_out = run({"damper": "linear", "observation": "full"}, n=2, steps=30)
    mixed, mixed_out = run(
        {"damper": "linear", "observation": "mixed", "reward_weights": {"hop": 0.5}}, n=2, steps=30
    )
    info = {name: mixed_out[..., mixed.layout.info][..., k] for k, name in enumerate(INFO)}
    obs = mixed_out[..., mixed.layout.observation]
    assert obs.shape[-1] == 3
    wheel = info["wheel_acceleration"]
    np.testing.assert_allclose(obs[..., 1], wheel / 10.0, rtol=1e-12)
    np.testing.assert_allclose(obs[..., 2], info["time"], rtol=1e-12)
    # body velocity / 0.5, as in the "full" mode
    np.testing.assert_allclose(obs[..., 0], plain_out[..., plain.layout.observation][..., 1])
    terms = dict(
        zip(
            mixed.layout.term_names,
            np.moveaxis(mixed_out[..., mixed.layout.terms], -1, 0),
            strict=True,
        )
    )
    assert set(terms) == {*spec.REWARD_TERMS, "hop"}
    # the hop term is -0.5 mean((a_u / 10)^2) over the sub-steps: at least the end-of-period
    # sample's order, negative, and the reward is the sum of the terms
    assert np.all(terms["hop"] < 0)
    np.testing.assert_allclose(mixed_out[..., mixed.layout.reward], sum(terms.values()), rtol=1e-12)
    # the other terms did not move
    for name in ("comfort", "rattle", "road_holding"):
        k = plain.layout.term_names.index(name)
        np.testing.assert_allclose(
            terms[name], plain_out[..., plain.layout.terms][..., k], rtol=1e-12
        )


INFO = spec.INFO_KEYS


def test_an_unknown_quantity_in_a_table_is_refused(monkeypatch) -> None:
    monkeypatch.setitem(spec.OBSERVATIONS, "bad", (("body_jerk", "m/s^3", 1.0),))
    with pytest.raises(ValueError, match="names the quantity 'body_jerk'"):
        QuarterCarBatch(make_config(observation="bad"), 1)


def test_a_damper_without_a_compiled_form_is_refused_clearly() -> None:
    class Custom(LinearDamper):
        pass

    with pytest.raises(TypeError, match="Custom has no compiled form"):
        QuarterCarBatch(make_config(damper=Custom()), 1)


def test_narrow_memberships_are_taken_relative_to_the_closest_centre() -> None:
    """MFs so narrow that some inputs lie hundreds of widths from every centre: the compiled
    force still equals the numpy network (which normalises by the largest rule weight)."""
    from mr_suspension_env.engine.rig import drive

    data = json.loads((files("mr_suspension_env.dampers") / "data/anfis_paper.json").read_text())
    data["inputs"][0]["sigma"] = [0.2] * len(data["inputs"][0]["sigma"])  # mm, centres 13 apart
    narrow = AnfisDamper.from_dict(data)
    rng = np.random.default_rng(5)
    d, v = rng.uniform(-0.04, 0.04, (1, 2000)), rng.uniform(-0.4, 0.4, (1, 2000))
    current = rng.uniform(0.0, 0.8, (1, 2000))
    compiled = drive(narrow, d, v, current, dt=1e-3)
    expected = anfis_oracle.force(narrow, d, v, current)
    np.testing.assert_allclose(compiled, expected, rtol=1e-9, atol=1e-6)


def test_every_random_road_gives_each_car_its_own_realisation() -> None:
    """A user's random road (a Road whose reset draws) is copied per car, like the built-in
    ISO roads: the cars of a batch ride different roads, each the one a single car would."""
    from mr_suspension_env.roads import SineRoad

    class RandomPhaseSine(SineRoad):
        def reset(self, rng):
            self.phase = rng.uniform(0, 6.28)

        def elevation(self, t):
            return self.amplitude * np.sin(2 * np.pi * self.frequency * np.asarray(t) + self.phase)

        def velocity(self, t):
            w = 2 * np.pi * self.frequency
            return self.amplitude * w * np.cos(w * np.asarray(t) + self.phase)

    config = make_config(damper="linear", road=RandomPhaseSine(0.01, 2.0))
    batch = QuarterCarBatch(config, 3)
    batch.reset([0, 1, 2], [seeding.np_random(s)[0] for s in (0, 1, 2)])
    rows = np.array([batch.step(np.zeros(3)).copy() for _ in range(40)])
    single = QuarterCarBatch(config, 1)
    single.reset(0, seeding.np_random(2)[0])
    alone = np.array([single.step(np.zeros(1)).copy() for _ in range(40)])
    np.testing.assert_allclose(rows[:, 2], alone[:, 0], rtol=1e-12, atol=1e-15)
    assert not np.allclose(rows[:, 0], rows[:, 1])


def test_the_cache_folder_follows_every_compiled_source(tmp_path) -> None:
    """The key of the kernels' cache folder changes with any byte of any source they compile
    (here: the metrics module, inlined into the kernels), and with nothing else."""
    base = kernels.source_key()
    assert kernels.source_key() == base
    extra = tmp_path / "form.py"
    extra.write_text("x = 1\n")
    with_form = kernels.source_key((extra,))
    assert with_form != base
    extra.write_text("x = 2\n")
    assert kernels.source_key((extra,)) != with_form
    assert Path(kernels.PACKAGE, "metrics.py") in {
        f for pattern in kernels.SOURCES for f in kernels.PACKAGE.glob(pattern)
    }


@pytest.mark.slow
def test_an_edit_of_an_inlined_function_takes_effect_on_the_next_run(tmp_path) -> None:
    """End to end, as in an editable install: a copy of the package, a run that compiles and
    caches the kernels, an edit of the Wk filter step that the kernels inline (metrics.py,
    not the kernels' own file), and a second run that must see the edit."""
    import shutil

    import mr_suspension_env

    root = tmp_path / "src"
    shutil.copytree(Path(mr_suspension_env.__file__).parent, root / "mr_suspension_env")
    code = (
        "import numpy as np, gymnasium as gym, mr_suspension_env\n"
        "print(mr_suspension_env.__file__)\n"
        "env = gym.make('MRQuarterCar-v0', damper='linear', episode_length=0.05)\n"
        "env.reset(seed=0)\n"
        "for _ in range(5): *_, info = env.step(np.array([0.0]))\n"
        "print(info['episode_metrics']['weighted_rms'])\n"
    )
    # -S: no site processing, so the editable install's import hook cannot shadow the copy;
    # the installed dependencies come from site-packages on the path instead
    site_packages = sysconfig.get_paths()["purelib"]
    env = {
        "PYTHONPATH": os.pathsep.join([str(root), site_packages]),
        "MR_SUSPENSION_ENV_CACHE": str(tmp_path / "cache"),
    }

    def weighted_rms() -> float:
        done = subprocess.run(
            [sys.executable, "-S", "-c", code],
            env=env, cwd=tmp_path, capture_output=True, text=True, check=True,
        )  # fmt: skip
        lines = done.stdout.strip().splitlines()
        assert lines[0] == str(root / "mr_suspension_env" / "__init__.py")  # the copy ran
        return float(lines[-1])

    before = weighted_rms()
    assert weighted_rms() == before  # the cached kernels give the same
    metrics = root / "mr_suspension_env" / "metrics.py"
    text = metrics.read_text()
    edited = text.replace("    aw2 = value * value\n", "    aw2 = 4.0 * value * value\n")
    assert edited != text
    metrics.write_text(edited)
    assert weighted_rms() == pytest.approx(2.0 * before, rel=1e-12)
