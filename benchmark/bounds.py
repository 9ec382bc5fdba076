"""The recorded clairvoyant bounds and their replay in ``compare``.

A bound file (``mr-suspension bound``, :mod:`mr_suspension_env.benchmark.bound_cli`) holds,
for one scenario and episode length, the optimised commands of both problems
(:data:`~mr_suspension_env.benchmark.bound.GOALS`) for each road seed, and what they were
computed for: the scenario, the damper (a built-in name, or a parameter file by the SHA-256 of
its content, so that a moved file matches and an edited one does not), the vehicle, the
control period, the optimiser's iterations and the engine's physics fingerprint
(:mod:`mr_suspension_env.fingerprint`), and the 0 A figures of every road in the
environment. The bounds of the default scenarios are recorded in the package
(:data:`RECORDED`), for the default run and for ``--quick``.

``compare`` replays them (:class:`Replay`) as the rows ``bound [clairvoyant, comfort]`` and
``bound [clairvoyant, deflection]`` when a folder holds a bound of every scenario of the run
for its seeds and settings. Before the run it checks what a replay relies on: the file is the
scenario's (not another's under its name), it was computed on this engine's fingerprint, its
commands are finite and within the coil's range, and the 0 A ride of each road in today's
environment gives the 0 A figures the file recorded (to 1e-9 relative: a file of another
engine or damper fails here). A file that fails
a check is an error; one of other settings or seeds is a note, and the run goes on without
bound rows.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mr_suspension_env.benchmark import bound
from mr_suspension_env.benchmark.protocol import Scenario
from mr_suspension_env.controllers.base import Controller, Readings, as_action
from mr_suspension_env.controllers.corners import body_config
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.dampers.base import COIL_RANGE
from mr_suspension_env.dampers.forms import BUILT_IN
from mr_suspension_env.envs.body_spec import KINDS, make_body_config
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.fingerprint import car_fingerprint

#: The bounds recorded with the package.
RECORDED = Path(__file__).with_name("bounds")
#: The goals in the order of the table's rows.
GOALS = tuple(bound.GOALS)
#: The version of the file layout this module writes and reads.
FORMAT = 2
#: What a bound file was computed for; a file's seeds share them.
KEYS = (
    "scenario",
    "episode_length_s",
    "damper",
    "vehicle",
    "control_period",
    "iterations",
    "fingerprint",
)
#: How closely today's 0 A ride must give a file's 0 A figures: the same engine gives them
#: bit for bit; the margin allows a summation in another order.
PASSIVE_RTOL = 1e-9


def bound_name(goal: str) -> str:
    """The table's name of the bound of ``goal``: it reads the road ahead, and says so."""
    return f"bound [clairvoyant, {goal}]"


def file_name(scenario: Scenario) -> str:
    return f"{scenario.name}-{scenario.episode_length:g}s.npz"


def damper_identity(damper: str) -> str:
    """A built-in damper's name, or ``sha256:...`` of a parameter file's bytes."""
    if damper in BUILT_IN:
        return damper
    try:
        return "sha256:" + hashlib.sha256(Path(damper).expanduser().read_bytes()).hexdigest()
    except OSError as error:
        raise ValueError(f"cannot read the damper parameter file {damper}: {error}") from None


def scenario_config(scenario: Scenario, damper: str, vehicle: str):
    """The configuration of the environment ``scenario`` runs in: the quarter car's
    (EnvConfig) or the half or full car's (BodyCarConfig: the SUV's only)."""
    if scenario.car == "quarter":
        return make_config(damper=damper, vehicle=vehicle, **scenario.env_kwargs())
    if vehicle != "suv":
        raise ValueError(f"the half and full car are the SUV's; {scenario.name} takes no "
                         f"--vehicle {vehicle}")  # fmt: skip
    return make_body_config(scenario.car, damper=damper, **scenario.env_kwargs())


def commands_shape(scenario_name: str, seeds: int, periods: int) -> tuple[int, ...]:
    """The shape of a bound's commands: (seeds, periods) on the quarter car, (seeds, periods,
    corners) on the half and full car (``half:`` or ``full:`` before the scenario's road)."""
    car, colon, _ = scenario_name.partition(":")
    if not colon:
        return seeds, periods
    if car not in KINDS:
        raise ValueError(f"its scenario {scenario_name!r} names no car of {list(KINDS)}")
    return seeds, periods, len(KINDS[car][1])


def settings(scenario: Scenario, damper: str, vehicle: str, iterations: int) -> dict[str, Any]:
    """The :data:`KEYS` of a bound of ``scenario`` for these options."""
    config = scenario_config(scenario, damper, vehicle)
    return {
        "scenario": scenario.name,
        "episode_length_s": scenario.episode_length,
        "damper": damper_identity(damper),
        "vehicle": vehicle,
        "control_period": config.control_period,
        "iterations": iterations,
        "fingerprint": car_fingerprint(scenario.car),
    }


def passive_figures(
    scenario: Scenario, seeds: Sequence[int], damper: str, vehicle: str
) -> np.ndarray:
    """(seeds, 3): :data:`~mr_suspension_env.benchmark.bound.FIGURES` of every road at 0 A,
    driven by the environment as compare drives it."""
    config = scenario_config(scenario, damper, vehicle)
    shape = commands_shape(scenario.name, len(seeds), config.max_steps)
    policy = replay_policy("0 A", scenario, np.zeros(shape), observation=None)
    options = {"vehicle": vehicle} if scenario.car == "quarter" else {}  # the body cars': SUV
    metrics = run_policies([policy], seeds, car=scenario.car, damper=damper, **options,
                           **scenario.env_kwargs())[0]["0 A"]  # fmt: skip
    return np.stack([metrics[f] for f in bound.FIGURES], axis=1)


def write(path: Path, meta: dict[str, Any], commands: dict[str, np.ndarray]) -> None:
    """Write a bound file atomically (a temporary file renamed over ``path``) and
    reproducibly: the same content gives the same bytes (the archive's entries carry a fixed
    date, where ``numpy.savez`` stamps the time of writing)."""
    partial = path.with_name(f"{path.name}.{os.getpid()}.partial")  # this process's own
    arrays = {"meta": np.array(json.dumps(meta)), **commands}
    with partial.open("wb") as handle:
        with zipfile.ZipFile(handle, "w") as archive:
            for name, array in arrays.items():
                entry = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                entry.compress_type = zipfile.ZIP_DEFLATED
                with archive.open(entry, "w") as stream:
                    np.lib.format.write_array(stream, np.asarray(array), allow_pickle=False)
        handle.flush()
        os.fsync(handle.fileno())  # on the disk before it replaces the file it updates
    os.replace(partial, path)


def load(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(settings, {goal: commands (roads, periods)}) of a bound file, checked: its settings
    complete and sane, one 0 A figure triple a seed, the commands of the right shape, finite
    and within the coil's range. Anything else is a ValueError that names the file."""
    try:
        with np.load(path) as data:
            meta = json.loads(str(data["meta"]))
            commands = {goal: data[goal] for goal in GOALS}
        if meta.get("format") != FORMAT:
            raise ValueError(f"its format is {meta.get('format')!r}, not {FORMAT} (recompute it)")
        lacking = [key for key in (*KEYS, "seeds", "passive") if key not in meta]
        if lacking:
            raise KeyError(f"its settings lack {lacking}")
        period, length = float(meta["control_period"]), float(meta["episode_length_s"])
        if not (np.isfinite(period) and np.isfinite(length) and 0 < period <= length):
            raise ValueError(f"its control period {period} s and episode length {length} s "
                             "are not 0 < period <= length")  # fmt: skip
        seeds = meta["seeds"]
        if not all(isinstance(s, int) for s in seeds) or seeds != sorted(set(seeds)):
            raise ValueError("its seeds are not distinct integers in ascending order")
        if np.shape(meta["passive"]) != (len(seeds), len(bound.FIGURES)):
            raise ValueError("its 0 A figures are not one triple a seed")
        shape = commands_shape(str(meta["scenario"]), len(seeds), round(length / period))
        lo, hi = COIL_RANGE
        for goal, c in commands.items():
            if c.shape != shape:
                raise ValueError(f"its {goal} commands are not of shape {shape}")
            if not np.all(np.isfinite(c) & (c >= lo) & (c <= hi)):
                raise ValueError(f"its {goal} commands are not all within the coil's range "
                                 f"{lo:g}-{hi:g} A")  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile, EOFError) as error:
        raise ValueError(f"{path} is not a bound file of mr-suspension bound ({error})") from None
    return meta, commands


def find(
    folder: Path, scenario: Scenario, seeds: Sequence[int], damper: str, vehicle: str
) -> dict[str, np.ndarray] | str:
    """The recorded commands {goal: (len(seeds), periods)} of ``scenario`` in ``folder`` for
    ``seeds``, ``damper`` and ``vehicle``, or why there are none. A file that fails a check
    (:func:`load`, the scenario it holds, the 0 A figures of its roads today) raises a
    ValueError."""
    path = folder / file_name(scenario)
    if not path.is_file():
        return f"no bound of {scenario.name} ({scenario.episode_length:g} s) in {folder}"
    meta, commands = load(path)
    if (meta["scenario"], meta["episode_length_s"]) != (scenario.name, scenario.episode_length):
        raise ValueError(f"{path} holds the bound of {meta['scenario']} "
                         f"({meta['episode_length_s']:g} s), not of {scenario.name} "
                         f"({scenario.episode_length:g} s)")  # fmt: skip
    wanted = settings(scenario, damper, vehicle, meta["iterations"])
    for key in ("damper", "vehicle", "control_period"):  # another car's bound: no rows
        if meta[key] != wanted[key]:
            return (f"the bound of {scenario.name} in {path} is for {key}={meta[key]!r}, "
                    f"not {wanted[key]!r}")  # fmt: skip
    again = (f"mr-suspension bound --scenarios {scenario.name} --episode-length "
             f"{scenario.episode_length:g} --first-seed {min(seeds)} --seeds {len(seeds)} "
             f"--damper {damper} --vehicle {vehicle} --out {folder}")  # fmt: skip
    if meta["fingerprint"] != wanted["fingerprint"]:
        raise ValueError(f"{path} was computed on the engine of fingerprint "
                         f"{meta['fingerprint']}, not on this one's ({wanted['fingerprint']}): "
                         f"recompute it with {again}")  # fmt: skip
    rows = {seed: k for k, seed in enumerate(meta["seeds"])}
    missing = [s for s in seeds if s not in rows]
    if missing:
        shown = ", ".join(str(s) for s in missing[:3]) + (", ..." if len(missing) > 3 else "")
        return f"the bound of {scenario.name} in {path} lacks the seeds {shown}"
    chosen = [rows[s] for s in seeds]
    today = passive_figures(scenario, seeds, damper, vehicle)
    recorded = np.asarray(meta["passive"], dtype=float)[chosen]
    if not np.allclose(today, recorded, rtol=PASSIVE_RTOL, atol=0.0):
        worst = float(np.max(np.abs(today / recorded - 1.0)))
        raise ValueError(f"{path}: the 0 A rides of its roads differ from the figures it "
                         f"recorded (by up to {worst:.2g} relative): it was computed with "
                         f"another engine or damper; recompute it with {again}")  # fmt: skip
    return {goal: c[chosen] for goal, c in commands.items()}


class Replay(Controller):
    """Open loop: car k of the batch plays ``commands[k]`` [A], one command per step (the
    clairvoyant commands recorded for the road of its seed); it reads no observation. On the
    half and full car, :class:`BodyReplay`."""

    def __init__(self, env: Any, commands: np.ndarray) -> None:
        super().__init__(env)
        self.commands = np.asarray(commands, dtype=float)
        self.step = 0

    def reset(self) -> None:
        self.step = 0

    def current(self, x: Readings) -> np.ndarray:
        cars = next(iter(x.values())).shape[0]
        if cars != self.commands.shape[0] or self.step >= self.commands.shape[1]:
            raise ValueError(
                f"the replay holds {self.commands.shape[1]} steps of {self.commands.shape[0]} "
                f"cars; asked for step {self.step} of {cars}"
            )
        self.step += 1
        return self.commands[:, self.step - 1]


class BodyReplay:
    """:class:`Replay` on a half or full car: car k plays ``commands[k]`` (periods, corners)
    [A], every damper's command of each step."""

    def __init__(self, env: Any, commands: np.ndarray) -> None:
        self.config = body_config(env)
        self.commands = np.asarray(commands, dtype=float)
        corners = self.config.corners
        if self.commands.ndim != 3 or self.commands.shape[2] != corners:
            raise ValueError(f"a replay on the {self.config.kind} car takes commands of shape "
                             f"(cars, periods, {corners}); got {self.commands.shape}")  # fmt: skip
        self.step = 0

    def reset(self) -> None:
        self.step = 0

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        cars = np.shape(observation)[0]
        if cars != self.commands.shape[0] or self.step >= self.commands.shape[1]:
            raise ValueError(f"the replay holds {self.commands.shape[1]} steps of "
                             f"{self.commands.shape[0]} cars; asked for step {self.step} of "
                             f"{cars}")  # fmt: skip
        self.step += 1
        current = self.commands[:, self.step - 1]
        return as_action(current, self.config.damper.current_range, self.config.action_mode), state


def replay_policy(name: str, scenario: Scenario, commands: np.ndarray, **options: Any) -> Policy:
    """The policy ``name`` that replays ``commands`` on the car of ``scenario`` (``options``:
    the Policy's; on the half and full car it reads the sensors, the cheapest mode)."""
    if scenario.car == "quarter":
        return Policy(name, lambda env: Replay(env, commands), **options)
    options["observation"] = "sensors"
    return Policy(name, lambda env: BodyReplay(env, commands), **options)


def bound_policies(
    folder: Path, scenarios: Sequence[Scenario], seeds: Sequence[int], damper: str, vehicle: str
) -> tuple[dict[str, list[Policy]], list[str]]:
    """The replayed bounds of every scenario ({scenario name: policies}), or none and the
    reasons when a scenario has no bound for these seeds and options; a file that fails a
    check raises a ValueError (:func:`find`)."""
    found = {s.name: find(folder, s, seeds, damper, vehicle) for s in scenarios}
    missing = [why for why in found.values() if isinstance(why, str)]
    if missing:
        return {}, missing
    by_name = {s.name: s for s in scenarios}
    policies = {
        name: [replay_policy(bound_name(goal), by_name[name], commands[goal], kind="bound")
               for goal in GOALS]
        for name, commands in found.items()
    }  # fmt: skip
    return policies, []
