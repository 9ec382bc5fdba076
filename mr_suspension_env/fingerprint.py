"""The physics fingerprint of every registered environment: what a result was computed on.

Researchers cite an environment by its ID; a result must mean next year what it means today.
For each ID the package records a golden ride (``data/golden_rides.json``): one episode of
1 s (100 control periods) from the reset with seed :data:`SEED`, the coil commands of
:func:`commands` (the same for every car), the default observation with its sensor noise, for
each damper model of :data:`DAMPERS`. It holds every observation and reward and the episode's
metrics. ``tests/test_fingerprint.py`` drives the rides again and fails when any number
differs from its golden value by more than :data:`RTOL` of that series' largest magnitude.

The fingerprint of an ID is the first 12 hex digits of the SHA-256 of its golden rides as
recorded (:func:`fingerprint`). It changes only when the rides are recorded anew, which the
versioning rule ties to the ID: a change of the dynamics, reward, observation, action or
episode that moves a golden value is a new version of the ID (``-v1``), recorded with
``python -m mr_suspension_env.fingerprint --record``. Results files, bound files and trained
agents carry the fingerprint of the environment they ran on, and ``compare`` checks it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mr_suspension_env.base.version import package_version
from mr_suspension_env.envs import MRFullCarEnv, MRHalfCarEnv, MRQuarterCarEnv

#: The registered environments and their actions per step (one coil per damper).
IDS = {"MRQuarterCar-v0": 1, "MRHalfCar-v0": 2, "MRFullCar-v0": 4}
#: The class each ID makes (the registered entry points; gym.make's wrappers change no number).
ENVS = {"MRQuarterCar-v0": MRQuarterCarEnv, "MRHalfCar-v0": MRHalfCarEnv,
        "MRFullCar-v0": MRFullCarEnv}  # fmt: skip
#: The environment of each car.
CAR_IDS = {"quarter": "MRQuarterCar-v0", "half": "MRHalfCar-v0", "full": "MRFullCar-v0"}
#: The damper models of the golden rides.
DAMPERS = ("anfis", "lugre", "linear")
#: The reset seed and length [s] of a golden ride.
SEED, LENGTH = 20_261_222, 1.0
#: The tolerance of the golden test, relative to the largest magnitude of each series. The
#: engine is deterministic; what may differ between machines and library versions is the
#: order of floating-point operations (a compiler's contraction into fused multiply-adds,
#: libm's last bit), each a relative change near 1e-16, which 100 periods of a damped car
#: carry through without growth. 1e-11 leaves that a margin of about a thousand, and still
#: fails on a spring rate changed by 1e-9.
RTOL = 1e-11
#: The golden rides, in the package.
GOLDEN = resources.files("mr_suspension_env") / "data" / "golden_rides.json"


def commands(steps: int, coils: int) -> np.ndarray:
    """(steps, coils) coil commands [A]: two sines of incommensurate periods over 0-0.8 A,
    each coil a phase apart, so that the ride sweeps the damper's whole current range."""
    t = np.arange(steps)[:, None]
    phase = np.arange(coils)[None, :]
    shape = 0.5 + 0.3 * np.sin(0.37 * t + phase) + 0.2 * np.sin(0.113 * t + 2.0 * phase)
    return (0.8 * np.clip(shape, 0.0, 1.0)).astype(np.float32)


def ride(env_id: str, damper: str, **env_kwargs: Any) -> dict[str, Any]:
    """The golden ride of ``env_id`` with ``damper``: observations (steps + 1, k), rewards
    (steps,) and the episode metrics of the last step (``env_kwargs``: other environment
    arguments, to see what moves the ride)."""
    env = ENVS[env_id](damper=damper, episode_length=LENGTH, **env_kwargs)
    obs, _ = env.reset(seed=SEED)
    observations, rewards = [obs], []
    for action in commands(round(LENGTH / 0.01), IDS[env_id]):
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
    if not truncated or terminated:
        raise RuntimeError(f"the golden ride of {env_id} did not end at {LENGTH} s")
    metrics = {key: np.asarray(value, dtype=float).tolist()  # the numbers (not the labels)
               for key, value in info["episode_metrics"].items()
               if not isinstance(value, str)}  # fmt: skip
    return {"observations": np.array(observations).tolist(),
            "rewards": [float(r) for r in rewards], "metrics": metrics}  # fmt: skip


def _digest(rides: dict[str, Any]) -> str:
    text = json.dumps(rides, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


@cache
def golden() -> dict[str, Any]:
    """{env ID: {"fingerprint", "rides": {damper: ride}}} as recorded in the package."""
    return json.loads(GOLDEN.read_text())


def fingerprint(env_id: str) -> str:
    """The fingerprint of the registered environment ``env_id`` (module docstring)."""
    if env_id not in IDS:
        raise ValueError(f"no fingerprint of {env_id!r}; the environments are {list(IDS)}")
    return golden()[env_id]["fingerprint"]


def car_fingerprint(car: str = "quarter") -> str:
    """The fingerprint of the environment of ``car`` (quarter, half or full)."""
    if car not in CAR_IDS:
        raise ValueError(f"unknown car {car!r}; choose one of {list(CAR_IDS)}")
    return fingerprint(CAR_IDS[car])


def provenance(car: str = "quarter") -> dict[str, str]:
    """What a results file records of what produced it: the package version, the environment
    ID and its fingerprint."""
    return {"package_version": package_version(), "env_id": CAR_IDS[car],
            "fingerprint": car_fingerprint(car)}  # fmt: skip


def differences(env_id: str, **env_kwargs: Any) -> dict[str, float]:
    """{damper/series: largest difference of today's ride (with ``env_kwargs``) from the
    golden one, relative to the series' largest golden magnitude}."""
    out = {}
    for damper, recorded in golden()[env_id]["rides"].items():
        today = ride(env_id, damper, **env_kwargs)
        series = {"observations": None, "rewards": None,
                  **{f"metrics/{key}": key for key in recorded["metrics"]}}  # fmt: skip
        for name, key in series.items():
            want = np.asarray(recorded[name] if key is None else recorded["metrics"][key])
            got = np.asarray(today[name] if key is None else today["metrics"][key])
            if got.shape != want.shape:
                out[f"{damper}/{name}"] = math.inf
                continue
            scale = max(float(np.max(np.abs(want), initial=0.0)), 1e-300)
            out[f"{damper}/{name}"] = float(np.max(np.abs(got - want), initial=0.0)) / scale
    return out


def record(path: Path) -> dict[str, str]:
    """Drive every golden ride and write them with their fingerprints to ``path``."""
    data = {}
    for env_id in IDS:
        rides = {damper: ride(env_id, damper) for damper in DAMPERS}
        data[env_id] = {"fingerprint": _digest(rides), "rides": rides}
    path.write_text(json.dumps(data, indent=0) + "\n")
    return {env_id: entry["fingerprint"] for env_id, entry in data.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description="the golden rides and their fingerprints")
    parser.add_argument("--record", action="store_true",
                        help="drive the rides and write them into the package (a new version "
                             "of every ID whose fingerprint changes)")  # fmt: skip
    args = parser.parse_args()
    if args.record:
        print(json.dumps(record(Path(str(GOLDEN))), indent=1))
        return
    for env_id in IDS:
        worst = max(differences(env_id).values())
        print(f"{env_id}: fingerprint {fingerprint(env_id)}, largest relative difference "
              f"from the golden rides {worst:.2g} (tolerance {RTOL:g})")  # fmt: skip


__all__ = ["CAR_IDS", "IDS", "RTOL", "car_fingerprint", "differences", "fingerprint", "golden",
           "provenance", "ride"]  # fmt: skip

if __name__ == "__main__":
    main()
