"""The native vector environment equals N single environments."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401
from mr_suspension_env.engine.kernels import PARALLEL_FROM
from mr_suspension_env.envs import MRQuarterCarVectorEnv


# a batch below PARALLEL_FROM steps on the calling thread, one from it in numba's parallel loop
@pytest.mark.parametrize("damper, n", [
    ("anfis", 3), ("lugre", 3), ("anfis", PARALLEL_FROM["quarter"]),
])  # fmt: skip
def test_vector_env_matches_single_envs_across_autoreset(damper: str, n: int) -> None:
    seed, steps = 11, 130
    kwargs = {"damper": damper, "episode_length": 0.5}  # 50 steps: two autoresets
    vec = gym.make_vec(
        "MRQuarterCar-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs
    )
    assert isinstance(vec.unwrapped, MRQuarterCarVectorEnv)
    parallel = vec.unwrapped.batch.step_kernel.__name__ == "step_many"
    assert parallel == (n >= PARALLEL_FROM["quarter"])
    singles = [gym.make("MRQuarterCar-v0", **kwargs) for _ in range(n)]
    v_obs, _ = vec.reset(seed=seed)
    s_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_allclose(v_obs, np.array(s_obs), rtol=1e-12, atol=1e-15)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, n, 1)).astype(np.float32)
    done = [False] * n
    for k in range(steps):
        v_obs, v_rew, v_term, v_trunc, v_info = vec.step(actions[k])
        for i, env in enumerate(singles):
            if done[i]:  # next-step autoreset: the vector env restarted this car now
                obs, reward, truncated = env.reset()[0], 0.0, False
                done[i] = False
            else:
                obs, reward, _, truncated, info = env.step(actions[k, i])
                done[i] = truncated
                if truncated:
                    assert v_info["_episode_metrics"][i]
                    for key in ("weighted_rms", "deflection_rms", "tyre_lift_offs"):
                        assert v_info["episode_metrics"][key][i] == pytest.approx(
                            info["episode_metrics"][key], rel=1e-9
                        )
                assert v_info["damper_force"][i] == pytest.approx(
                    info["damper_force"], rel=1e-9, abs=1e-9
                )
            np.testing.assert_allclose(v_obs[i], obs, rtol=1e-9, atol=1e-12)
            assert v_rew[i] == pytest.approx(reward, rel=1e-9, abs=1e-12)
            assert v_trunc[i] == truncated and not v_term[i]


def test_vector_env_spaces_and_bad_actions() -> None:
    vec = gym.make_vec("MRQuarterCar-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert vec.observation_space.shape == (4, 5)
    assert vec.action_space.shape == (4, 1)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected an action of shape \(4, 1\)"):
        vec.step(np.zeros((3, 1)))
    bad = np.zeros((4, 1))
    bad[2] = np.inf
    with pytest.raises(ValueError, match="finite"):
        vec.step(bad)


def test_the_vector_env_refuses_a_step_before_reset() -> None:
    envs = gym.make_vec("MRQuarterCar-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((2, 1), dtype=np.float32))


def test_an_empty_road_class_is_refused() -> None:
    with pytest.raises(ValueError, match="road class"):
        gym.make("MRQuarterCar-v0", road_class="")


def test_a_failed_step_names_its_cars_and_asks_for_a_reset() -> None:
    """A damper far too stiff for the step (10^9 N s/m, one RK4 step a period) diverges."""
    from mr_suspension_env.dampers import LinearDamper

    stiff = LinearDamper(c_min=1e9, c_max=1e9)
    envs = gym.make_vec("MRQuarterCar-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        damper=stiff, substeps=1)  # fmt: skip
    envs.reset(seed=0)
    with pytest.raises(FloatingPointError, match=r"\(cars \[0, 1, 2\]\)"):
        envs.step(np.zeros((3, 1), dtype=np.float32))
    with pytest.raises(RuntimeError, match="after a failed step"):
        envs.step(np.zeros((3, 1), dtype=np.float32))
    envs.reset(seed=0)  # and it runs again


def test_an_unwritable_kernel_cache_says_what_to_set(tmp_path) -> None:
    import os
    import subprocess
    import sys

    code = "import gymnasium as gym, mr_suspension_env; gym.make('MRQuarterCar-v0')"
    env = dict(os.environ, MR_SUSPENSION_ENV_CACHE="/proc/no-such-cache")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode != 0
    assert "set MR_SUSPENSION_ENV_CACHE to a writable folder" in done.stderr


def test_a_corrupt_kernel_cache_says_that_deleting_it_is_safe(tmp_path) -> None:
    import os
    import shutil
    import subprocess
    import sys

    from mr_suspension_env.engine import kernels

    gym.make("MRQuarterCar-v0").reset(seed=0)  # the look kernel is in this process's cache
    folder = Path(kernels.kernels("mr_suspension_env.dampers.anfis_form").__file__).parent
    shutil.copytree(folder, tmp_path / "cache" / folder.name)  # the default damper's kernels
    for index in (tmp_path / "cache").rglob("*.nbi"):
        index.write_bytes(b"garbage")
    code = "import gymnasium as gym, mr_suspension_env; gym.make('MRQuarterCar-v0').reset(seed=0)"
    env = dict(os.environ, MR_SUSPENSION_ENV_CACHE=str(tmp_path / "cache"))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode != 0
    assert "is corrupt" in done.stderr and "deleting that folder is always safe" in done.stderr
