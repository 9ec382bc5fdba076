"""Behaviour cloning of the NMPC (``mr-suspension imitate``) at a tiny budget: the clone fits
the expert's actions better than their mean does, and its run folder is an agent that
``compare`` loads and that acts as the clone."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from mr_suspension_env.agents import imitation
from mr_suspension_env.agents.policy import agent_policy, load
from mr_suspension_env.controllers import NMPC
from mr_suspension_env.controllers.evaluate import run_policies
from mr_suspension_env.envs.spec import make_config


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("imitate") / "nmpc-imitation"
    return imitation.imitate(out, roads=2, epochs=400, eval_every=200, validation_roads=1,
                             net_arch=(32, 32), episode_length=0.5)  # fmt: skip


def test_the_clone_fits_the_expert_better_than_its_mean(run):
    rows = (run / "evaluations.csv").read_text().splitlines()
    assert rows[0].startswith("epochs,timesteps,seconds,loss")
    last = dict(zip(rows[0].split(","), rows[-1].split(","), strict=True))
    _, actions, _ = imitation.demonstrations([0, 1], episode_length=0.5)  # the same roads
    assert int(last["timesteps"]) == actions.size == 100
    assert float(last["loss"]) < 0.5 * np.var(actions)


def test_the_run_is_an_agent_of_compare(run):
    config = yaml.safe_load((run / "config.yaml").read_text())
    assert config["algo"] == "ppo" and config["env_kwargs"] == imitation.ENV_KWARGS
    # the expert is the NMPC at its defaults, on the environment the agent observes
    expert = NMPC(make_config(**imitation.ENV_KWARGS, **imitation.ROAD))
    assert config["imitation"]["expert"]["NMPC"] == expert.parameters()
    policy = agent_policy(run)
    assert policy.observation == "kalman-wk" and policy.kind == "agent"
    metrics = run_policies([policy], [1_000_000], preview=True, **imitation.ROAD,
                           episode_length=0.5)[0][policy.name]  # fmt: skip
    assert np.isfinite(metrics["weighted_rms"]).all()
    # the loaded agent acts as the cloned network: the normalised observation through the
    # policy's mean, clipped to the action space
    import torch

    predictor, _ = load(run)
    obs = np.random.default_rng(0).normal(size=(3, predictor.normalizer.obs_rms.mean.size))
    action, _ = predictor.predict(obs.astype(np.float32))
    normal = torch.as_tensor(predictor.normalizer.normalize_obs(obs.astype(np.float32)))
    with torch.no_grad():
        mean = imitation._policy_mean(predictor.model.policy, normal).numpy()
    np.testing.assert_allclose(action, np.clip(mean, -1, 1), rtol=1e-6)
