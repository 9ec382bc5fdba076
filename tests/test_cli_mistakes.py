"""User mistakes on the command line end in one line that says what is wrong, a non-zero exit
and no traceback: each case is one that raised a traceback, ran silently wrong or lost work
before (the reliability issue's reproductions). The bound's own cases are in
``tests/benchmark/test_bound_files.py``."""

from __future__ import annotations

import json
import shutil
from importlib import resources

import pytest

from mr_suspension_env.benchmark.robustness import cases
from mr_suspension_env.cli import main

DATA = resources.files("mr_suspension_env.dampers") / "data"
SHIPPED = resources.files("mr_suspension_env.agents") / "shipped" / "ppo-kalman"
TINY = ["compare", "--seeds", "2", "--episode-length", "0.5", "--controllers", "none",
        "--no-shipped", "--frequencies", "0", "--no-progress", "--currents", "0,0.8"]  # fmt: skip


def _anfis(change) -> dict:
    document = json.loads((DATA / "anfis_paper.json").read_text())
    change(document)
    return document


def _files(folder):
    """The damper files and run folders the cases name, written into ``folder``."""
    documents = {
        "range80.json": _anfis(lambda d: d["training_domain"].update(current_a=[0, 80])),
        "negative.json": _anfis(lambda d: d.update(
            consequents=[[-abs(c) for c in row] for row in d["consequents"]])),
        "huge.json": _anfis(lambda d: d.update(
            consequents=[[1e6 * c for c in row] for row in d["consequents"]])),
        "lugre_crossed.json": {**json.loads((DATA / "lugre_identified.json").read_text()),
                               "current_range": [0.8, 0]},
    }  # fmt: skip
    for name, document in documents.items():
        (folder / name).write_text(json.dumps(document))
    for name in ("run", "sac", "yaml", "zip", "lacking", "engine"):
        shutil.copytree(SHIPPED, folder / name)
    sac = folder / "sac" / "config.yaml"
    sac.write_text(sac.read_text().replace("algo: ppo", "algo: sac"))
    (folder / "yaml" / "config.yaml").write_text("algo: [ppo\n")
    (folder / "zip" / "model.zip").write_bytes(b"PK\x03\x04 not a model")
    (folder / "lacking" / "config.yaml").unlink()
    engine = folder / "engine" / "config.yaml"
    engine.write_text(engine.read_text().replace("fingerprint: 66b7cd259a1d",
                                                 "fingerprint: 0123456789ab"))  # fmt: skip


CASES = {
    "damper range": ([*TINY, "--damper", "{dir}/range80.json"], "current range is 0-80 A"),
    "crossed LuGre range": ([*TINY, "--damper", "{dir}/lugre_crossed.json"], "current range"),
    "negative consequents": ([*TINY, "--damper", "{dir}/negative.json"], "cannot be driven"),
    "huge consequents": ([*TINY, "--damper", "{dir}/huge.json"], "cannot be driven"),
    "fast bump": ([*TINY, "--scenarios", "bump@1000"], "at most 100"),
    "fast road": ([*TINY, "--scenarios", "C@1e9"], "at most 100"),
    "doubled scenario": ([*TINY, "--scenarios", "C@20,C@20"], "C@20 more than once"),
    "too many seeds": (["compare", "--seeds", "100000000"], "from 2 to 10000"),
    "agent of another algo": ([*TINY, "--agent", "{dir}/sac"], "as the sac model"),
    "agent without config": ([*TINY, "--agent", "{dir}/lacking"], "it lacks config.yaml"),
    "resume, bad yaml": (["train", "--resume", "{dir}/yaml"], "config.yaml cannot be read"),
    "resume, damaged model": (["train", "--resume", "{dir}/zip"], "damaged"),
    "resume, other seed": (["train", "--resume", "{dir}/run", "--seed", "5"],
                           "continues the run as it began; leave out --seed 5"),
    "resume, other env": (["train", "--resume", "{dir}/run", "--env-kwargs", '{"speed": 30}'],
                          "leave out --env-kwargs"),
    "resume, fewer steps": (["train", "--resume", "{dir}/run", "--timesteps", "8192"],
                            "--timesteps is the run's total budget"),
    "resume, other engine": (["train", "--resume", "{dir}/engine"],
                             "trained on the engine of fingerprint 0123456789ab"),
    "resume, hyperparameters": (["train", "--resume", "{dir}/run", "--hyperparams", "x.yml"],
                                "leave out --hyperparams x.yml"),
    "sweep without variants": (["sweep", "--variants", "", "--out", "{dir}/s"],
                               "at least one variant"),
    "sweep into ''": (["sweep", "--out", ""], "--out needs a folder name"),
}  # fmt: skip


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("mistakes")
    _files(path)
    return path


@pytest.mark.parametrize("case", list(CASES))
def test_a_mistake_is_one_line_and_a_non_zero_exit(case, folder, capsys):
    argv, message = CASES[case]
    argv = [a.replace("{dir}", str(folder)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(folder / f"out-{case.replace(' ', '-')}")]
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse: its usage line and the error
        code = stop.code
    err = capsys.readouterr().err
    assert code not in (0, None) and message in err
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and "Traceback" not in err


def test_robustness_has_no_damper_case_for_a_damper_without_another_model():
    assert "damper anfis" in cases("lugre", "suv") and "damper lugre" in cases("anfis", "suv")
    for damper in ("linear", "my-damper.json"):
        assert not [name for name in cases(damper, "suv") if name.startswith("damper")]


def test_an_unknown_environment_argument_names_the_environment():
    import gymnasium as gym

    import mr_suspension_env  # noqa: F401

    with pytest.raises(TypeError, match=r"the quarter car \(MRQuarterCar-v0\) takes no argument "
                                         r"'tracks'; its arguments are damper, road"):  # fmt: skip
        gym.make("MRQuarterCar-v0", tracks="left")
    with pytest.raises(TypeError, match=r"MRFullCar-v0\) takes no argument 'randomise'"):
        gym.make("MRFullCar-v0", randomise=True)


def test_the_body_mpc_refuses_observations_far_outside_what_a_car_does():
    """OSQP took 1e30 for infinity and failed with a bare OSQPException: 1."""
    import gymnasium as gym
    import numpy as np

    from mr_suspension_env.controllers import BodyMPC

    env = gym.make("MRFullCar-v0", observation="kalman-body")
    obs, _ = env.reset(seed=1)
    mpc = BodyMPC(env)
    with pytest.raises(ValueError, match="far outside what the car does"):
        mpc.predict(np.full_like(obs, 1e30))
    with pytest.raises(ValueError, match=r"episode_start needs one entry per observation \(2\)"):
        mpc.predict(np.stack([obs, obs]), episode_start=np.ones(5))
