"""The clairvoyant bound: the best a policy could do on a road it knows in advance.

For every road of a scenario the bound is the sequence of commands (one current per control
period) that minimises, with the whole road known,

* ``comfort``: a_w (the Wk-weighted RMS body acceleration) with the RMS deflection and the RMS
  dynamic tyre load no worse than at 0 A on the same road;
* ``deflection``: the RMS deflection with a_w and the tyre load no worse than at 0 A.

The figures are the episode metrics over the whole episode, as ``compare`` scores them. The
rides and their gradients come from the engine (through
:mod:`mr_suspension_env.controllers.commanded`: the environment's own period run forward,
then its discrete adjoint), the Wk filter and its transpose from scipy; L-BFGS-B (scipy)
optimises within the current range. The constraints enter as a quadratic penalty on their
relative excess, in rounds of rising weight (:data:`PENALTIES`), each starting from the last.
:func:`optimise` takes several roads as one problem (the sum of their separate problems);
``mr-suspension bound`` gives it one road at a time, so that each road is written when done.
It is a local optimum: a lower bound on what the damper allows, not a proof of the least a_w.

``compare`` replays the recorded commands (:class:`Replay`) in the environment with the other
policies, on the same roads, so the bound's figures in its tables are the environment's.
On the half and full car (:class:`BodyRide`) the commands are every damper's, and the problems
hold more figures: ``comfort`` minimises a_w at the seat with the pitch and roll (We-weighted
RMS) and each corner's deflection and tyre load no worse than at 0 A; ``deflection`` minimises
the RMS deflection over the corners with a_w, pitch, roll and each corner's tyre load no worse.

Dampers without internal states only (the ANFIS and the linear model).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium.utils import seeding

from mr_suspension_env.controllers.body_commanded import BodyCommandedRide
from mr_suspension_env.controllers.commanded import START_STATE, CommandedRide
from mr_suspension_env.engine.body_adjoint import DEFLECTION, PITCH, ROLL, SEAT, TYRE
from mr_suspension_env.engine.kernels import PARALLEL_FROM
from mr_suspension_env.envs.spec import EnvConfig
from mr_suspension_env.metrics import filter_transpose, we_filter, weighted_acceleration, wk_filter

#: The problems: the figure each minimises; the other two are held at 0 A's.
GOALS = {"comfort": "weighted_rms", "deflection": "deflection_rms"}
#: The figures the problems read, in the order of :meth:`Ride.figures`.
FIGURES = ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms")
#: The penalty weights of the rounds, on the squared relative excess of a held figure.
PENALTIES = (1e2, 1e4)
#: L-BFGS-B iterations per round at most.
ITERATIONS = 300


class Ride:
    """The episode figures of command sequences on the known roads of ``seeds`` (the roads
    cars of an environment of ``config`` reset with those seeds drive), and their gradient
    with respect to the commands."""

    #: the figures of :meth:`figures`, in order
    names = FIGURES

    def __init__(self, config: EnvConfig, seeds: Sequence[int]) -> None:
        self.check(config)
        self.config, self.seeds = config, [int(s) for s in seeds]
        # the roads in parallel where the environment's batches step in parallel (the same
        # figures either way: each road's ride is its own)
        self.ride = CommandedRide(config, parallel=len(self.seeds) >= PARALLEL_FROM["quarter"])
        self.road_z, self.road_v = road_stages(config, self.ride.offsets, self.seeds)
        self._start = np.zeros((len(self.seeds), len(START_STATE)))  # at rest, as after a reset

    @staticmethod
    def check(config: EnvConfig) -> None:
        """Refuse a configuration the bound cannot ride: a damper with internal states."""
        CommandedRide.check(config, "the clairvoyant bound")

    @property
    def shape(self) -> tuple[int, int]:
        """(roads, periods): the shape of a command array."""
        return len(self.seeds), self.config.max_steps

    def held(self, goal: str) -> np.ndarray:
        """Which figures problem ``goal`` holds at 0 A's (all but its own)."""
        return np.array([name != GOALS[goal] for name in self.names])

    def run(self, commands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The samples (roads, 3, steps: a_s, deflection, tyre load) and the stage derivatives
        of ``commands`` (roads, periods) [A]."""
        if np.shape(commands) != self.shape:
            raise ValueError(f"commands must have shape {self.shape}; got {np.shape(commands)}")
        return self.ride.run(commands, self._start, self.road_z, self.road_v)

    def figures(self, commands: np.ndarray) -> np.ndarray:
        """(roads, 3): :data:`FIGURES` of each road under ``commands``."""
        return self._figures(self.run(commands)[0])[0]

    def _figures(self, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        weighted = weighted_acceleration(samples[:, 0], self.ride.h)
        static = self.ride.static_load
        figures = np.stack(
            [
                np.sqrt(np.mean(weighted**2, axis=1)),
                np.sqrt(np.mean(samples[:, 1] ** 2, axis=1)),
                np.sqrt(np.mean((samples[:, 2] - static) ** 2, axis=1)) / static,
            ],
            axis=1,
        )
        return figures, weighted

    def value_and_gradient(
        self, commands: np.ndarray, objective: Callable[[np.ndarray], tuple[float, np.ndarray]]
    ) -> tuple[float, np.ndarray]:
        """``objective(figures)`` -> (value, d value / d figures (roads, 3)) and the gradient of
        the value with respect to ``commands`` (roads, periods)."""
        samples, jac = self.run(commands)
        figures, weighted = self._figures(samples)
        value, d_figures = objective(figures)
        count, static = samples.shape[2], self.ride.static_load
        # d figure / d sample, through the transpose of the causal Wk filter
        d_aw = filter_transpose(wk_filter(1.0 / self.ride.h), weighted) / figures[:, :1]
        d_deflection = samples[:, 1] / figures[:, 1:2]
        d_load = (samples[:, 2] - static) / (figures[:, 2:3] * static**2)
        weights = np.stack([d_aw, d_deflection, d_load], axis=1) / count
        weights *= d_figures[:, :, None]
        return value, self.ride.gradient(jac, weights)


class BodyRide:
    """:class:`Ride` for a half or full car: the figures (:attr:`names`) and gradients of
    every damper's command sequences (roads, periods, corners) on the known roads of
    ``seeds``."""

    def __init__(self, config, seeds: Sequence[int]) -> None:
        self.check(config)
        self.config, self.seeds = config, [int(s) for s in seeds]
        self.ride = BodyCommandedRide(config, parallel=len(self.seeds) >= PARALLEL_FROM["body"])
        self.corners = config.corners
        self.road_z, self.road_v = self.ride.road_stages(self.seeds)
        self._start = np.zeros((len(self.seeds), self.ride.start_size))  # at rest, coils off
        h = self.ride.h
        self._wk, self._we = wk_filter(1.0 / h), we_filter(1.0 / h)
        rotations = ("pitch_weighted_rms", "roll_weighted_rms")[: 2 if self.corners == 4 else 1]
        #: the headline figures, the rotations (a half car has no roll), then each corner's
        #: deflection and tyre load RMS
        self.names = (*FIGURES, *rotations,
                      *(f"deflection_rms_{c}" for c in config.corner_names),
                      *(f"dynamic_tyre_load_rms_{c}" for c in config.corner_names))  # fmt: skip

    @staticmethod
    def check(config) -> None:
        CommandedRide.check(config, "the clairvoyant bound")

    @property
    def shape(self) -> tuple[int, int, int]:
        """(roads, periods, corners): the shape of a command array."""
        return len(self.seeds), self.config.max_steps, self.corners

    def held(self, goal: str) -> np.ndarray:
        """Which figures problem ``goal`` holds at 0 A's: the rotations and each corner's
        deflection and tyre load for comfort; a_w, the rotations and each corner's tyre load
        for the deflection."""
        if goal == "comfort":
            return np.array([n not in FIGURES for n in self.names])
        kept = ("weighted_rms", "pitch", "roll", "dynamic_tyre_load_rms_")
        return np.array([n.startswith(kept) for n in self.names])

    def run(self, commands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if np.shape(commands) != self.shape:
            raise ValueError(f"commands must have shape {self.shape}; got {np.shape(commands)}")
        return self.ride.run(commands, self._start, self.road_z, self.road_v)

    def figures(self, commands: np.ndarray) -> np.ndarray:
        """(roads, len(names)): :attr:`names` of each road under ``commands``."""
        return self._figures(self.run(commands)[0])[0]

    def _signals(self, samples: np.ndarray) -> tuple[list, np.ndarray, np.ndarray]:
        """The signals whose RMS are the figures: the weighted seat, pitch (and roll)
        accelerations, each (signal, its filter, its sample row, its figure's column); each
        corner's deflection; each corner's dynamic tyre load (of the static)."""
        from scipy import signal

        rows = [(self._wk, SEAT, 0), (self._we, PITCH, 3)]  # a_w, then the rotations
        if self.corners == 4:
            rows.append((self._we, ROLL, 4))
        weighted = [(signal.sosfilt(sos, samples[:, row], axis=-1), sos, row, column)
                    for sos, row, column in rows]  # fmt: skip
        c, static = self.corners, self.ride.static_load[None, :, None]
        tyre = (samples[:, TYRE : TYRE + c] - static) / static
        return weighted, samples[:, DEFLECTION : DEFLECTION + c], tyre

    def _figures(self, samples: np.ndarray):
        weighted, deflection, tyre = self._signals(samples)
        rms = lambda x: np.sqrt(np.mean(x**2, axis=-1))  # noqa: E731
        d_c, t_c = rms(deflection), rms(tyre)  # (roads, corners)
        aw, *rotations = (rms(w) for w, _, _, _ in weighted)
        over_corners = (np.sqrt(np.mean(x**2, axis=1)) for x in (d_c, t_c))
        figures = np.column_stack([aw, *over_corners, *rotations, d_c, t_c])
        return figures, (weighted, deflection, tyre)

    def value_and_gradient(self, commands: np.ndarray, objective):
        """``objective(figures)`` -> (value, d value / d figures) and the gradient of the value
        with respect to ``commands`` (roads, periods, corners)."""
        samples, jac = self.run(commands)
        figures, (weighted, deflection, tyre) = self._figures(samples)
        value, g = objective(figures)
        count, c = samples.shape[2], self.corners
        weights = np.zeros(samples.shape)
        # d figure / d sample: an RMS's is its signal / (count * RMS), through the filters
        for w, sos, row, col in weighted:
            back = filter_transpose(sos, w)
            weights[:, row] = g[:, col : col + 1] * back / (count * figures[:, col : col + 1])
        first = 3 + len(weighted) - 1  # each corner's deflection, then its tyre load
        d_c, t_c = figures[:, first : first + c], figures[:, first + c : first + 2 * c]
        # a corner's own figure, and the mean over the corners' (figures 1 and 2)
        per_d = g[:, first : first + c] / d_c + g[:, 1:2] / (c * figures[:, 1:2])
        per_t = g[:, first + c : first + 2 * c] / t_c + g[:, 2:3] / (c * figures[:, 2:3])
        weights[:, DEFLECTION : DEFLECTION + c] = per_d[..., None] * deflection / count
        static = self.ride.static_load[None, :, None]
        weights[:, TYRE : TYRE + c] = per_t[..., None] * tyre / (count * static)
        return value, self.ride.gradient(jac, weights)


def ride_of(config, seeds: Sequence[int]) -> Ride | BodyRide:
    """The ride of ``config``'s car on the roads of ``seeds``: the quarter car's
    (:class:`Ride`) or the half or full car's (:class:`BodyRide`)."""
    return (Ride if isinstance(config, EnvConfig) else BodyRide)(config, seeds)


def road_stages(
    config: EnvConfig, offsets: np.ndarray, seeds: Sequence[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Elevation [m] and velocity [m/s] of each seed's road at the stage times ``offsets``
    (:func:`~mr_suspension_env.controllers.commanded.stage_offsets`) of every period, shape
    (seeds, steps, 3): the road a car of the environment reset with that seed drives (its
    generator draws the road first)."""
    t = (np.arange(config.max_steps)[:, None, None] * config.control_period + offsets).ravel()
    z, v = [], []
    road = config.road
    for seed in seeds:
        road.reset(seeding.np_random(int(seed))[0])
        z.append(road.elevation(t))
        v.append(road.velocity(t))
    shape = (len(seeds), config.max_steps * config.substeps, 3)
    return np.array(z).reshape(shape), np.array(v).reshape(shape)


@dataclass
class Bound:
    """The optimised commands of one problem on the roads of ``seeds``, with the figures
    (:data:`FIGURES`) the optimiser reached and those of 0 A on the same roads."""

    goal: str
    seeds: list[int]
    commands: np.ndarray  # A, (roads, periods), float32 as the environment's actions
    figures: np.ndarray  # (roads, 3)
    passive: np.ndarray  # (roads, 3), at 0 A
    evaluations: int
    seconds: float
    names: tuple[str, ...] = FIGURES  # the figures' names

    def change(self) -> np.ndarray:
        """(roads, 3): each figure's relative change against 0 A."""
        return self.figures / self.passive - 1.0

    def summary(self) -> dict:
        """What a bound file records of the optimisation: its cost and each road's changes."""
        change = 100 * self.change()
        return {
            "evaluations": self.evaluations,
            "seconds": round(self.seconds, 1),
            "change_pct": {
                f: [round(c, 3) for c in change[:, k]] for k, f in enumerate(self.names)
            },
        }


def objective(goal: str, passive: np.ndarray, penalty: float, held: np.ndarray | None = None,
              names: Sequence[str] = FIGURES):  # fmt: skip
    """The penalised problem ``goal`` as a function of the figures (roads, len(names)): the sum
    over roads of the goal's figure relative to 0 A's, plus ``penalty`` times the squared
    relative excess of each ``held`` figure (default: all but the goal's) over 0 A's; returns
    (value, d value / d figures)."""
    if goal not in GOALS:
        raise ValueError(f"unknown goal {goal!r}; choose from {list(GOALS)}")
    target = list(names).index(GOALS[goal])
    if held is None:
        held = np.arange(len(names)) != target

    def value(figures: np.ndarray) -> tuple[float, np.ndarray]:
        ratio = figures / passive
        excess = np.where(held, np.maximum(ratio - 1.0, 0.0), 0.0)
        total = ratio[:, target].sum() + penalty * np.sum(excess**2)
        grad = 2.0 * penalty * excess / passive
        grad[:, target] = 1.0 / passive[:, target]
        return float(total), grad

    return value


def optimise(
    config: EnvConfig,
    seeds: Sequence[int],
    goal: str,
    iterations: int = ITERATIONS,
    penalties: Sequence[float] = PENALTIES,
    ride: Ride | BodyRide | None = None,
) -> Bound:
    """The clairvoyant commands of problem ``goal`` (:data:`GOALS`) on the roads of ``seeds``:
    L-BFGS-B from the least current (0 A), one round of at most ``iterations`` per penalty
    weight; the held figures are those of the least current. ``ride`` (default: the quarter
    car's :class:`Ride`, or a :class:`BodyRide` for a half or full car's configuration) may be
    given to share its roads between the problems."""
    from scipy import optimize

    started = time.perf_counter()
    ride = ride or ride_of(config, seeds)
    lo, hi = config.damper.current_range
    commands = np.full(ride.shape, float(lo))
    passive = ride.figures(commands)
    evaluations = 0
    for penalty in penalties:
        problem = objective(goal, passive, penalty, ride.held(goal), ride.names)

        def fun(flat: np.ndarray, problem=problem) -> tuple[float, np.ndarray]:
            value, grad = ride.value_and_gradient(flat.reshape(ride.shape), problem)
            return value, grad.ravel()

        result = optimize.minimize(
            fun,
            commands.ravel(),
            jac=True,
            method="L-BFGS-B",
            bounds=[(lo, hi)] * commands.size,
            options={"maxiter": iterations},
        )
        commands = result.x.reshape(ride.shape)
        evaluations += result.nfev
    commands = np.clip(commands, lo, hi).astype(np.float32)
    return Bound(
        goal,
        ride.seeds,
        commands,
        ride.figures(commands.astype(float)),
        passive,
        evaluations,
        time.perf_counter() - started,
        tuple(ride.names),
    )
