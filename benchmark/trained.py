"""The trained agents of a compare run (``--agent``, ``--agents-from``, the shipped agents) as
policies, each checked against the run's damper, vehicle and sensors."""

from __future__ import annotations

import dataclasses
import importlib.util
import sys
from pathlib import Path

from mr_suspension_env.benchmark.aggregate import sweep_groups
from mr_suspension_env.fingerprint import car_fingerprint

#: The damper, vehicle, preview sensor and car of an agent whose configuration names none of
#: them: the environment's.
TRAINED_DEFAULTS = {"damper": "anfis", "vehicle": "suv", "preview": False, "car": "quarter"}
#: What an agent must share with the run whatever --allow-mismatch says: its observation and
#: action have another size otherwise.
SIZES = ("preview", "car")


def agent_policies(
    paths: list[Path],
    env_kwargs: dict[str, str],
    taken: dict[str, Path | None],
    shipped: bool = False,
    allow_mismatch: bool = False,
    labels: list[str] | None = None,
) -> list:
    """The trained agents at ``paths`` as policies. One trained on another damper or vehicle
    than ``env_kwargs`` name (its keys those of :data:`TRAINED_DEFAULTS`) is refused, or, for
    the ``shipped`` agents, left out with a note (silently if it is another car's or has
    another preview sensor); with ``allow_mismatch`` it runs, its name saying what it was
    trained on. One trained with or without the preview sensor, or on
    another car (quarter, half, full), unlike the run, is refused or left out always: its
    observation has another size. Names are unique: ``taken`` maps the names in use to their
    run folders (None for other policies) and gains the new ones; ``labels``, if given, name
    the agents (one per path) instead of their run folders."""
    if not paths:
        return []
    from mr_suspension_env.agents.policy import agent_policy, run_folder

    agents = []
    for k, path in enumerate(paths):
        run = run_folder(Path(path))[0].resolve()
        if run in taken.values():
            if shipped:  # also given with --agent: it runs once
                continue
            raise ValueError(f"the agent {path} is given twice")
        agent = agent_policy(path, None if labels is None else labels[k])
        trained = {key: agent.parameters["env_kwargs"].get(key, TRAINED_DEFAULTS[key])
                   for key in TRAINED_DEFAULTS}  # fmt: skip
        run_has = {key: env_kwargs.get(key, default) for key, default in TRAINED_DEFAULTS.items()}
        # the engine: an agent of another (or an unrecorded) fingerprint learnt other physics
        trained["engine"] = agent.parameters.get("fingerprint") or "unrecorded"
        run_has["engine"] = car_fingerprint(run_has["car"])
        wrong = [key for key in trained if trained[key] != run_has[key]]
        runs = not wrong or (allow_mismatch and not set(SIZES) & set(wrong))
        name = agent.name
        if name in taken:  # two run folders of one name: the parent folder tells them apart
            name = f"agent:{run.parent.name}/{run.name}"
        if wrong and runs:
            name += " [trained on " + ", ".join(_shown(key, trained[key]) for key in wrong) + "]"
        agent = dataclasses.replace(agent, name=name)
        taken[agent.name] = run
        if runs:
            agents.append(agent)
            continue
        what = ", ".join(f"{key}={trained[key]!r}" for key in wrong)
        if shipped and set(SIZES) & set(wrong):  # another car's or sensor's: not this run's
            continue
        if shipped:
            print(f"note: the shipped agent {agent.name} (trained with {what}) is left out",
                  file=sys.stderr)  # fmt: skip
            continue
        ran = ", ".join(f"{key}={run_has[key]!r}" for key in wrong)
        hint = (
            "its observation has another size"
            if set(SIZES) & set(wrong)
            else "--allow-mismatch runs it"
        )
        if trained["preview"] and not run_has["preview"]:
            hint += "; compare --preview gives every car the sensor"
        raise ValueError(f"{path} was trained with {what}; compare runs {ran} ({hint})")
    return agents


def _shown(key: str, value) -> str:
    return f"engine {value}" if key == "engine" else str(value)


def sweep_agent_policies(
    sweeps: list[Path],
    env_kwargs: dict[str, str],
    taken: dict[str, Path | None],
    allow_mismatch: bool,
) -> dict[str, list]:
    """{group: its agents} of every finished trial of the sweeps, named by their folders
    (``<variant>/<run>``, after the sweep's folder name when there are several sweeps)."""
    if sweeps and importlib.util.find_spec("rliable") is None:
        raise ValueError("--agents-from aggregates with rliable: pip install -e '.[sweep]'")
    folders = [Path(sweep).resolve() for sweep in sweeps]
    if len(set(folders)) != len(folders):
        raise ValueError(f"--agents-from: each sweep once, please; got {[str(s) for s in sweeps]}")
    groups: dict[str, list] = {}
    for sweep in sweeps:
        prefix = f"{Path(sweep).resolve().name}/" if len(sweeps) > 1 else ""
        for group, runs in sweep_groups(Path(sweep)).items():
            labels = [f"agent:{prefix}{run.parent.name}/{run.name}" for run in runs]
            clash = [label for label in labels if label in taken]
            if clash:
                raise ValueError(
                    f"two sweeps give the agent names {clash}: name their folders apart"
                )
            groups[prefix + group] = agent_policies(
                runs, env_kwargs, taken, allow_mismatch=allow_mismatch, labels=labels
            )
    return groups
