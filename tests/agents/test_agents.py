"""Stable-Baselines3 agents: the VecEnv adapter against DummyVecEnv, tiny training runs of each
algorithm (save, load, deterministic predictions), resume, rl-zoo3 on our hyper-parameter
file, and a trained agent in the benchmark."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan

import mr_suspension_env
from mr_suspension_env.agents import policy as agent_policy
from mr_suspension_env.agents import shipped_agents
from mr_suspension_env.agents.config import load_hyperparams
from mr_suspension_env.agents.train import train
from mr_suspension_env.agents.vec_env import NativeVecEnv
from mr_suspension_env.benchmark.trained import agent_policies as _agents
from mr_suspension_env.cli import main
from mr_suspension_env.fingerprint import car_fingerprint

ROOT = Path(__file__).resolve().parents[2]
SHORT = {"episode_length": 0.05}  # 5 steps: episodes end inside the tests
TINY = {
    "ppo": {"n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 2},
    "sac": {"n_envs": 2, "learning_starts": 32, "buffer_size": 1000, "batch_size": 32},
    "td3": {"n_envs": 2, "learning_starts": 32, "buffer_size": 1000, "batch_size": 32},
}


def _rollout(venv, steps: int, seed: int = 7):
    rng = np.random.default_rng(0)
    venv.seed(seed)
    obs = [venv.reset()]
    rewards, dones, terminal = [], [], []
    for _ in range(steps):
        action = rng.uniform(-1, 1, size=(venv.num_envs, 1)).astype(np.float32)
        o, r, d, infos = venv.step(action)
        obs.append(o)
        rewards.append(r)
        dones.append(d)
        terminal.append([info.get("terminal_observation") for info in infos])
    return np.array(obs), np.array(rewards), np.array(dones), terminal


def test_native_vec_env_gives_the_transitions_of_dummy_vec_env():
    native = _rollout(NativeVecEnv(3, **SHORT), 12)
    dummy = _rollout(DummyVecEnv([lambda: gym.make("MRQuarterCar-v0", **SHORT)] * 3), 12)
    np.testing.assert_allclose(native[0], dummy[0], rtol=1e-6, atol=1e-7)  # observations
    np.testing.assert_allclose(native[1], dummy[1], rtol=1e-5, atol=1e-7)  # rewards
    np.testing.assert_array_equal(native[2], dummy[2])  # dones: at steps 5 and 10
    assert native[2][4].all() and native[2][9].all() and not native[2][5].any()
    for step in (4, 9):
        for car in range(3):
            np.testing.assert_allclose(native[3][step][car], dummy[3][step][car], rtol=1e-6)


def test_native_vec_env_runs_under_sb3_checks():
    venv = VecCheckNan(NativeVecEnv(2, **SHORT), raise_exception=True, check_inf=True)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=16,
        batch_size=16,
        n_epochs=1,
        seed=0,
        policy_kwargs={"net_arch": [8]},
        device="cpu",
    )
    model.learn(64)
    assert model.num_timesteps == 64
    _, _, _, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert isinstance(infos, list) and len(infos) == 2


def test_fixed_seeds_repeat_the_same_roads():
    venv = NativeVecEnv(2, fixed_seeds=[900_000, 900_001], **SHORT)
    first = venv.reset()
    for _ in range(5):
        obs, _, done, _ = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert done.all()
    np.testing.assert_array_equal(obs, first)


def test_hyperparameter_files_read_in_rl_zoo3_format(tmp_path):
    for algo in ("ppo", "sac", "td3"):
        params = load_hyperparams(algo)
        assert params["n_envs"] == 16 and params["policy"] == "MlpPolicy"
        assert params["policy_kwargs"]["net_arch"] == [64, 64]
    other = tmp_path / "other.yml"
    other.write_text("Pendulum-v1:\n  n_envs: 1\n")
    with pytest.raises(ValueError, match="no entry 'MRQuarterCar-v0'"):
        load_hyperparams("ppo", other)
    with pytest.raises(ValueError, match="cannot read the hyper-parameter file"):
        load_hyperparams("ppo", ROOT / "pyproject.toml")


def test_linear_schedules_follow_rl_zoo3():
    """``lin_<value>`` means what rl-zoo3's own linear_schedule makes of it."""
    from rl_zoo3.utils import linear_schedule as zoo_schedule

    from mr_suspension_env.agents.config import read_schedules

    ours = read_schedules({"learning_rate": "lin_3e-4", "clip_range": "lin_0.2", "gamma": 0.99})
    for progress in (1.0, 0.7, 0.0):
        assert ours["learning_rate"](progress) == zoo_schedule(3e-4)(progress)
        assert ours["clip_range"](progress) == zoo_schedule(0.2)(progress)
    assert ours["gamma"] == 0.99
    with pytest.raises(ValueError, match="learning_rate: cannot read 'lin_fast'"):
        read_schedules({"learning_rate": "lin_fast"})


def _tiny_run(algo: str, out: Path, timesteps: int = 128):
    return train(
        algo,
        timesteps,
        0,
        {"episode_length": 0.3},
        out=out,
        eval_freq=64,
        n_eval=2,
        checkpoint_freq=64,
        progress_bar=False,
        overrides={**TINY[algo], "policy_kwargs": {"net_arch": [8]}},
    )


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_each_algorithm_trains_saves_loads_and_predicts_deterministically(algo, tmp_path):
    run = _tiny_run(algo, tmp_path)
    for name in ("config.yaml", "model.zip", "vecnormalize.pkl", "evaluations.csv"):
        assert (run / name).exists()
    first, _ = agent_policy.load(run)
    second, _ = agent_policy.load(run / "model.zip")
    obs = NativeVecEnv(4).reset()
    a1, _ = first.predict(obs)
    a2, _ = second.predict(obs)
    np.testing.assert_array_equal(a1, a2)
    np.testing.assert_array_equal(a1, first.predict(obs)[0])
    assert a1.shape == (4, 1) and np.all(np.abs(a1) <= 1)


def test_resume_continues_the_step_count_and_the_normalisation(tmp_path):
    import pickle

    run = _tiny_run("ppo", tmp_path, timesteps=128)
    with (run / "vecnormalize.pkl").open("rb") as handle:
        before = pickle.load(handle).obs_rms.count
    train("ppo", 256, resume=run, eval_freq=64, n_eval=2, checkpoint_freq=64, progress_bar=False)
    assert PPO.load(run / "model.zip").num_timesteps == 256
    with (run / "vecnormalize.pkl").open("rb") as handle:
        after = pickle.load(handle).obs_rms.count
    # continued, not restarted: 2 cars x 64 more steps and the 2 observations of the reset
    # that starts learning again
    assert after == pytest.approx(before + 128 + 2)
    with pytest.raises(FileExistsError):
        _tiny_run("ppo", tmp_path)


def test_a_trained_agent_enters_the_benchmark_table(tmp_path, capsys):
    run = _tiny_run("ppo", tmp_path / "runs")
    out = tmp_path / "compare"
    code = main(
        [
            "compare",
            "--scenarios",
            "C@20",
            "--seeds",
            "2",
            "--episode-length",
            "0.3",
            "--controllers",
            "none",
            "--no-reference",
            "--currents",
            "0,0.8",
            "--frequencies",
            "0",
            "--no-progress",
            "--no-shipped",
            "--out",
            str(out),
            "--agent",
            str(run),
        ]
    )
    assert code == 0
    document = json.loads((out / "results.json").read_text())
    names = [p["name"] for p in document["policies"]]
    assert names == ["0.0 A", "0.8 A", "agent:ppo-seed0"]
    assert "agent:ppo-seed0" in document["frontier_gains"]


def test_train_refuses_bad_input_before_training(tmp_path, capsys):
    assert main(["train", "--env-kwargs", "{not json", "--out", str(tmp_path)]) == 2
    assert "JSON" in capsys.readouterr().err
    assert main(["train", "--env-kwargs", '{"speed": "fast"}', "--out", str(tmp_path)]) == 2
    assert "speed" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


@pytest.mark.slow  # about 30 s, most of it rl_zoo3's start-up in a subprocess
def test_rl_zoo3_trains_with_our_hyperparameter_file(tmp_path):
    pytest.importorskip("rl_zoo3")
    command = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "MRQuarterCar-v0",
        "--gym-packages",
        "mr_suspension_env",
        "--conf-file",
        str(ROOT / "agents/hyperparams/ppo.yml"),
        "-n",
        "256",
        "--eval-freq",
        "-1",
        "-f",
        str(tmp_path),
        "--seed",
        "0",
        "--hyperparams",
        "n_envs:2",
        "n_steps:64",
        "batch_size:64",
        "policy_kwargs:dict(net_arch=[8])",
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert list(tmp_path.rglob("*.zip"))


def test_the_shipped_agent_loads_and_drives_one_episode():
    run = ROOT / "agents" / "shipped" / "ppo-kalman"
    predictor, config = agent_policy.load(run)
    assert config["env_kwargs"]["observation"] == "kalman" and config["timesteps"] == 4_000_000
    env = gym.make("MRQuarterCar-v0", **config["env_kwargs"])
    obs, _ = env.reset(seed=1_000_000)
    steps = 0
    while True:
        action, _ = predictor.predict(obs[None])
        assert action.shape == (1, 1) and abs(float(action[0, 0])) <= 1.0
        obs, _, terminated, truncated, info = env.step(action[0])
        steps += 1
        if terminated or truncated:
            break
    assert steps == 2000
    metrics = info["episode_metrics"]
    # the recorded benchmark drove the same road (the first evaluation seed) in the vector
    # environment, the policy on a batch of observations (float32 rounding may differ)
    recorded = json.loads((ROOT / "experiments/results/compare/results.json").read_text())
    figure = recorded["per_seed"]["C@20"]["agent:ppo-kalman"]["weighted_rms"][0]
    assert metrics["weighted_rms"] == pytest.approx(figure, rel=1e-4)


def test_an_agent_runs_only_on_the_damper_vehicle_and_sensors_it_was_trained_on(capsys):
    """The shipped agent's config names neither damper nor vehicle: trained on the defaults."""
    assert [path.name for path in shipped_agents()] == [
        "nmpc-imitation", "ppo-full-kalman", "ppo-kalman"
    ]  # fmt: skip
    shipped = [ROOT / "agents" / "shipped" / "ppo-kalman"]  # the quarter car's
    assert len(_agents(shipped, {"damper": "anfis", "vehicle": "suv", "preview": False}, {})) == 1
    assert (
        _agents(shipped, {"damper": "lugre", "vehicle": "suv", "preview": False}, {}, shipped=True)
        == []
    )
    assert "left out" in capsys.readouterr().err
    with pytest.raises(ValueError, match="damper='anfis'"):
        _agents(shipped, {"damper": "lugre", "vehicle": "suv", "preview": False}, {})
    # trained without the preview sensor: never in a preview run, --allow-mismatch or not
    preview = {"damper": "anfis", "vehicle": "suv", "preview": True}
    assert _agents(shipped, preview, {}, shipped=True, allow_mismatch=True) == []
    with pytest.raises(ValueError, match=r"preview=False; .*another size"):
        _agents(shipped, preview, {}, allow_mismatch=True)


def test_a_second_resume_continues_from_the_first_resumes_model(tmp_path):
    """Checkpoints at 64 and 128 steps; the first resume ends at 256 without a checkpoint
    (its model.zip is the newest), the second must continue from there, not from 128."""
    import pickle

    run = _tiny_run("ppo", tmp_path, timesteps=128)
    again = {"eval_freq": 64, "n_eval": 2, "checkpoint_freq": 10_000, "progress_bar": False}
    train("ppo", 256, resume=run, **again)
    with (run / "vecnormalize.pkl").open("rb") as handle:
        before = pickle.load(handle).obs_rms.count
    train("ppo", 320, resume=run, **again)
    assert PPO.load(run / "model.zip").num_timesteps == 320
    with (run / "vecnormalize.pkl").open("rb") as handle:
        after = pickle.load(handle).obs_rms.count
    assert after == pytest.approx(before + 2 * 32 + 2)  # 64 more steps of 2 cars, one reset


def test_a_resume_without_its_normalisation_statistics_is_refused(tmp_path):
    run = _tiny_run("ppo", tmp_path, timesteps=64)
    for stats in [run / "vecnormalize.pkl", *(run / "checkpoints").glob("*vecnormalize*")]:
        stats.unlink()
    with pytest.raises(FileNotFoundError, match="normalisation statistics"):
        train("ppo", 128, resume=run, eval_freq=64, n_eval=2, progress_bar=False)


def test_an_agent_without_its_normalisation_statistics_is_refused(tmp_path):
    run = _tiny_run("ppo", tmp_path)
    (run / "vecnormalize.pkl").unlink()
    with pytest.raises(FileNotFoundError, match=r"vecnormalize\.pkl"):
        agent_policy.load(run)
    (run / "config.yaml").write_text("hyperparams: {}\n")
    with pytest.raises(ValueError, match="algo"):
        agent_policy.load(run)


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_an_interrupted_training_saves_a_checkpoint_and_resumes_from_it(how, tmp_path, monkeypatch):
    """Ctrl-C or SIGTERM (a real signal to this process) in the middle of learning: a
    checkpoint with its statistics at the steps reached, and resume continues from there; a
    folder with nothing saved restarts."""
    from mr_suspension_env.agents import train as training

    learn = PPO.learn

    def interrupted(self, total_timesteps, **kwargs):
        learn(self, 64, **kwargs)  # two rollouts of 2 cars x 32 steps, then the interruption
        if how == "ctrl-c":
            raise KeyboardInterrupt
        os.kill(os.getpid(), signal.SIGTERM)  # the handler raises KeyboardInterrupt ...
        time.sleep(30)  # ... here at the latest; without it, SIGTERM would end pytest
        raise AssertionError("SIGTERM did not interrupt the training")

    monkeypatch.setattr(PPO, "learn", interrupted)
    rare = {"eval_freq": 64, "n_eval": 2, "checkpoint_freq": 10_000, "progress_bar": False}
    tiny = {**TINY["ppo"], "policy_kwargs": {"net_arch": [8]}}
    with pytest.raises(training.TrainingInterrupted, match="interrupted at 64 steps"):
        train("ppo", 256, 0, {"episode_length": 0.3}, out=tmp_path, overrides=tiny, **rare)
    run = tmp_path / "ppo-seed0"
    assert (run / "checkpoints" / "rl_model_64_steps.zip").exists()
    assert (run / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl").exists()
    monkeypatch.setattr(PPO, "learn", learn)
    train("ppo", 128, resume=run, **rare)
    assert PPO.load(run / "model.zip").num_timesteps == 128
    # a run folder that holds a configuration but no model starts afresh
    empty = tmp_path / "again"
    (empty / "ppo-seed0").mkdir(parents=True)
    (empty / "ppo-seed0" / "config.yaml").write_text((run / "config.yaml").read_text())
    assert _tiny_run("ppo", empty, timesteps=64).name == "ppo-seed0"


def test_agent_names_are_unique_by_construction(tmp_path):
    """Two runs whose folders share a name are told apart by their parents; the shipped agent
    given again by path runs once."""
    first = _tiny_run("ppo", tmp_path / "a")
    second = _tiny_run("ppo", tmp_path / "b")
    taken: dict = {}
    names = [
        a.name
        for a in _agents(
            [first, second], {"damper": "anfis", "vehicle": "suv", "preview": False}, taken
        )
    ]
    assert names == ["agent:ppo-seed0", "agent:b/ppo-seed0"]
    with pytest.raises(ValueError, match="given twice"):
        _agents([first], {"damper": "anfis", "vehicle": "suv", "preview": False}, taken)
    shipped = shipped_agents()
    suv = {"damper": "anfis", "vehicle": "suv", "preview": False}
    given = {}
    quarter = ROOT / "agents" / "shipped" / "ppo-kalman"
    assert len(_agents([quarter / "model.zip"], suv, given)) == 1  # by path, as --agent
    assert _agents(shipped, suv, given, shipped=True) == []  # then not again


def test_corrupt_statistics_and_a_file_to_resume_are_one_line_errors(tmp_path):
    run = _tiny_run("ppo", tmp_path)
    (run / "vecnormalize.pkl").write_bytes(b"not a pickle")
    with pytest.raises(ValueError, match="not readable normalisation statistics"):
        agent_policy.load(run)
    with pytest.raises(FileNotFoundError, match="not a run folder"):
        train("ppo", 256, resume=run / "model.zip", progress_bar=False)


def test_the_budget_and_the_runs_configuration_say_what_ran(tmp_path, capsys):
    """A budget under one PPO rollout (2 cars x 32 steps) is refused; one off the rollouts is
    trained to the next rollout and recorded so; resumes are recorded; an evaluation interval
    over the budget is reported."""
    import yaml

    with pytest.raises(ValueError, match="less than one rollout"):
        _tiny_run("ppo", tmp_path / "short", timesteps=32)
    run = _tiny_run("ppo", tmp_path, timesteps=96)  # one and a half rollouts
    config = yaml.safe_load((run / "config.yaml").read_text())
    assert (config["timesteps"], config["timesteps_trained"]) == (96, 128)
    train("ppo", 1024, resume=run, eval_freq=10_000, n_eval=2, progress_bar=False, command="again")
    config = yaml.safe_load((run / "config.yaml").read_text())
    assert config["resumes"] == [{"command": "again", "from_steps": 128, "to_steps": 1024}]
    assert config["timesteps_trained"] == 1024
    assert "no evaluation" in capsys.readouterr().err


def test_a_resume_keeps_the_runs_intervals_and_a_refused_seed_leaves_no_folder(tmp_path):
    import yaml

    run = _tiny_run("ppo", tmp_path, timesteps=128)  # evaluations and checkpoints every 64
    train("ppo", 256, resume=run, n_eval=2, progress_bar=False)
    config = yaml.safe_load((run / "config.yaml").read_text())
    assert (config["eval_freq"], config["checkpoint_freq"]) == (64, 64)
    assert config["fingerprint"] == car_fingerprint("quarter")  # what it was trained on
    assert config["package_version"] == mr_suspension_env.__version__
    assert (run / "checkpoints" / "rl_model_256_steps.zip").exists()  # the run's own interval
    with pytest.raises(ValueError, match="training seeds"):
        train("ppo", 64, 899_999, out=tmp_path / "refused", overrides=TINY["ppo"])
    assert not (tmp_path / "refused").exists()


def test_results_name_a_shipped_agent_by_its_folder_in_the_package(tmp_path, monkeypatch):
    from mr_suspension_env.agents import SHIPPED

    assert agent_policy.shown_path(SHIPPED / "ppo-kalman") == (
        "mr_suspension_env/agents/shipped/ppo-kalman"
    )
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "a").mkdir(parents=True)
    assert agent_policy.shown_path(tmp_path / "runs" / "a") == "runs/a"


def test_a_mismatch_runs_only_when_asked_and_says_so():
    shipped = shipped_agents()
    lugre = {"damper": "lugre", "vehicle": "suv", "preview": False}
    (agent,) = _agents(shipped, lugre, {}, shipped=True, allow_mismatch=True)
    assert agent.name == "agent:ppo-kalman [trained on anfis]"


@pytest.mark.parametrize("recorded, shown", [("0123456789ab", "0123456789ab"),
                                              (None, "unrecorded")])  # fmt: skip
def test_an_agent_of_another_engine_runs_only_when_asked(tmp_path, recorded, shown):
    run = tmp_path / "ppo-kalman"
    shutil.copytree(ROOT / "agents" / "shipped" / "ppo-kalman", run)
    config = yaml.safe_load((run / "config.yaml").read_text())
    config.pop("fingerprint")
    if recorded:
        config["fingerprint"] = recorded
    (run / "config.yaml").write_text(yaml.safe_dump(config))
    suv = {"damper": "anfis", "vehicle": "suv", "preview": False}
    with pytest.raises(
        ValueError,
        match=rf"engine='{shown}'; compare runs "
        rf"engine='{car_fingerprint()}' \(--allow-mismatch",
    ):
        _agents([run], suv, {})
    (agent,) = _agents([run], suv, {}, allow_mismatch=True)
    assert agent.name == f"agent:ppo-kalman [trained on engine {shown}]"


def test_an_agent_trains_on_the_full_car_and_enters_its_benchmark_only(tmp_path, capsys):
    """``"car": "full"`` trains through the full car's vector env (four currents an action);
    the agent drives the full car's compare and is refused on the quarter car's whatever
    --allow-mismatch says (its observation and action have other sizes)."""
    run = train("ppo", 128, 0, {"car": "full", "episode_length": 0.3}, out=tmp_path / "runs",
                eval_freq=64, n_eval=2, checkpoint_freq=64, progress_bar=False,
                overrides={**TINY["ppo"], "policy_kwargs": {"net_arch": [8]}})  # fmt: skip
    predictor, config = agent_policy.load(run)
    assert config["env_kwargs"]["car"] == "full"
    obs = NativeVecEnv(3, car="full").reset()
    assert predictor.predict(obs)[0].shape == (3, 4)
    tiny = ["compare", "--seeds", "2", "--episode-length", "0.3", "--controllers", "none",
            "--no-reference", "--currents", "0,0.8", "--no-progress", "--no-shipped",
            "--agent", str(run)]  # fmt: skip
    assert main([*tiny, "--scenarios", "full:C@20", "--out", str(tmp_path / "full")]) == 0
    names = [p["name"] for p in json.loads((tmp_path / "full/results.json").read_text())
             ["policies"]]  # fmt: skip
    assert names == ["0.0 A", "0.8 A", "agent:ppo-seed0"]
    capsys.readouterr()
    quarter = [*tiny, "--scenarios", "C@20", "--allow-mismatch", "--out", str(tmp_path / "q")]
    assert main(quarter) == 2
    assert "car='full'" in capsys.readouterr().err


def test_the_shipped_full_car_agent_drives_its_recorded_episode():
    run = ROOT / "agents" / "shipped" / "ppo-full-kalman"
    predictor, config = agent_policy.load(run)
    kwargs = dict(config["env_kwargs"])
    assert kwargs.pop("car") == "full" and config["timesteps"] == 4_000_000
    env = gym.make("MRFullCar-v0", **kwargs)
    obs, _ = env.reset(seed=1_000_000)
    truncated = False
    while not truncated:
        action, _ = predictor.predict(obs[None])
        obs, _, _, truncated, info = env.step(action[0])
    # the recorded benchmark drove the same road (the first evaluation seed) in the vector
    # environment, the policy on a batch of observations (float32 rounding may differ)
    recorded = json.loads((ROOT / "experiments/results/compare-full/results.json").read_text())
    figure = recorded["per_seed"]["full:C@20"]["agent:ppo-full-kalman"]["weighted_rms"][0]
    assert info["episode_metrics"]["weighted_rms"] == pytest.approx(figure, rel=1e-4)
