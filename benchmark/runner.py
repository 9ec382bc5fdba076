"""Running the benchmark: every policy of a scenario on the same roads, the transmissibility on
sine roads, and the car-steps a run takes."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    SETTLE_FRACTION,
    SINE_SCHEDULE,
    Scenario,
)
from mr_suspension_env.benchmark.results import Result
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.envs import VECTOR_ENVS
from mr_suspension_env.frequency import sine_schedule, transmissibility_at
from mr_suspension_env.roads import Road, make_road


def ride(
    scenario: Scenario,
    policies: Sequence[Policy],
    seeds: Sequence[int],
    progress: Callable[[int], None] = lambda steps: None,
    **env_kwargs: Any,
) -> tuple[dict[str, dict[str, np.ndarray]], tuple[np.ndarray, dict[str, np.ndarray]] | None]:
    """Episode metrics of every policy on every seed of ``scenario``: {policy name: {metric:
    array over seeds}}, and on a deterministic road (a bump) the peak body acceleration, the
    settling time and the time series of the first seed (times, {policy: body acceleration})
    (None on a random road). ``progress(car_steps)`` is called after each step."""
    event = not scenario.random
    metrics, times, series = run_policies(
        policies, seeds, event, progress, car=scenario.car, **scenario.env_kwargs(), **env_kwargs
    )
    if not event:
        return metrics, None
    arrival = make_road(scenario.road, speed=scenario.speed).start / scenario.speed
    for name, accel in series.items():
        accel = np.abs(accel)  # (steps, seeds)
        peak = accel.max(axis=0)
        last = len(times) - 1 - np.argmax((accel > SETTLE_FRACTION * peak)[::-1], axis=0)
        metrics[name] |= {"peak_body_acceleration": peak, "settling_time": times[last] - arrival}
    return metrics, (times, {name: accel[:, 0] for name, accel in series.items()})


class SineBank(Road):
    """Car k rides z_r = amplitude sin(2 pi f t) with f = frequencies[k % len(frequencies)]
    [Hz]: a frequency response of many cars in one vector environment. The environment
    samples a road that is not one of the core's own forms in numpy, on the times of all its
    cars at once (shape (cars, K)), so the frequency can vary along the first axis."""

    name = "sine-bank"

    def __init__(self, amplitude: float, frequencies: Sequence[float]) -> None:
        self.amplitude = float(amplitude)
        self.omega = 2 * math.pi * np.asarray(frequencies, dtype=float)

    def _omega(self, t: np.ndarray) -> np.ndarray:
        if t.ndim != 2:
            raise ValueError(f"SineBank is sampled on (cars, K) times; got shape {t.shape}")
        return np.resize(self.omega, t.shape[0])[:, None]

    def elevation(self, t: Any) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return self.amplitude * np.sin(self._omega(t) * t)

    def velocity(self, t: Any) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        omega = self._omega(t)
        return self.amplitude * omega * np.cos(omega * t)


def transmissibility(
    policies: Sequence[Policy],
    frequencies: Sequence[float],
    amplitude: float = 0.002,
    seed: int = EVALUATION_SEEDS_FROM,
    progress: Callable[[int], None] = lambda steps: None,
    **env_kwargs: Any,
) -> dict[str, np.ndarray]:
    """|a_s / (-(2 pi f)^2 z_r)| of each policy at each frequency [Hz] on sine roads of
    ``amplitude`` [m]: {policy name: array over frequencies}. All frequencies run at once, one
    car each, for the lowest frequency's schedule (:data:`SINE_SCHEDULE`); each is measured
    over its own last whole periods."""
    dt = env_kwargs.get("control_period", 0.01)
    schedules = [sine_schedule(f, dt, *SINE_SCHEDULE) for f in frequencies]
    n_total = max(total for total, _ in schedules)
    road = SineBank(amplitude, frequencies)  # car k * len(frequencies) + j: frequency j
    _, times, series = run_policies(
        policies,
        [seed] * len(frequencies),
        True,
        progress,
        road=road,
        episode_length=n_total * dt,
        **env_kwargs,
    )
    out = {}
    for name, accel in series.items():
        out[name] = np.array(
            [
                abs(transmissibility_at(times[-measure:], accel[-measure:, j], f, amplitude))
                for j, (f, (_, measure)) in enumerate(zip(frequencies, schedules, strict=True))
            ]
        )
    return out


def compare(
    scenarios: Sequence[Scenario],
    policies: Sequence[Policy],
    seeds: Sequence[int],
    frequencies: Sequence[float] = (),
    amplitude: float = 0.002,
    progress: Any = None,
    bounds: dict[str, list[Policy]] | None = None,
    **env_kwargs: Any,
) -> Result:
    """Run every policy on every scenario and seed, and the transmissibility at
    ``frequencies`` (sine roads of ``amplitude`` [m]); the bump time series is the first
    deterministic scenario's, first seed. ``bounds`` holds each scenario's own replayed
    bounds (:func:`mr_suspension_env.benchmark.bounds.bound_policies`): the same names for
    every scenario, run beside the policies on the same roads, not on the sine roads.
    ``progress`` is a tqdm-like object (``update(n)``) or None."""
    if not scenarios:
        raise ValueError("need at least one scenario")
    bounds = bounds or {}
    extra = [[p.name for p in bounds.get(s.name, [])] for s in scenarios]
    if any(names != extra[0] for names in extra):
        raise ValueError(f"every scenario needs the same bounds; got {extra}")
    names = [p.name for p in policies] + extra[0]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names must be unique; got {names}")
    low = [s for s in seeds if s < EVALUATION_SEEDS_FROM]
    if low:
        raise ValueError(
            f"evaluation seeds start at {EVALUATION_SEEDS_FROM} (lower ones tune controllers "
            f"and train agents); got {low[:3]}"
        )
    tick = progress.update if progress is not None else (lambda steps: None)
    metrics, bump = {}, None
    for scenario in scenarios:
        riders = [*policies, *bounds.get(scenario.name, [])]
        metrics[scenario.name], series = ride(scenario, riders, seeds, tick, **env_kwargs)
        bump = bump or series
    result = Result(
        list(scenarios),
        [*policies, *bounds.get(scenarios[0].name, [])],
        [int(s) for s in seeds],
        metrics,
        bump=bump,
        settings={"amplitude_m": amplitude},
    )
    if frequencies:
        result.frequencies = [float(f) for f in frequencies]
        result.transmissibility = transmissibility(
            policies, frequencies, amplitude, progress=tick, **env_kwargs
        )
    return result


def work(
    scenarios: Sequence[Scenario],
    policies: Sequence[Policy],
    seeds: Sequence[int],
    frequencies: Sequence[float],
    control_period: float = 0.01,
    bounds: int = 0,
) -> int:
    """The car-steps :func:`compare` takes (for a progress bar), with ``bounds`` replayed bounds
    per scenario."""
    riders = len(policies) + bounds
    steps = sum(round(s.episode_length / control_period) * riders * len(seeds) for s in scenarios)
    if frequencies:
        longest = max(sine_schedule(f, control_period, *SINE_SCHEDULE)[0] for f in frequencies)
        steps += longest * len(frequencies) * len(policies)
    return steps


def compile_first(env_kwargs: dict[str, str], car: str, cars: int) -> None:
    """One step of ``cars`` cars, the run's batch (the quarter car with the Kalman
    observation): whatever kernels the run needs and the cache lacks compile now, announced on
    lines of their own, not under the progress bar (whose first estimate of the time left
    would count the compilation)."""
    mode = "kalman" if car == "quarter" else "privileged"
    try:  # the damper of a parameter file is first built and driven here
        env = VECTOR_ENVS[car](num_envs=cars, observation=mode, **env_kwargs)  # its kernel
        env.reset(seed=EVALUATION_SEEDS_FROM)
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    except (ValueError, FloatingPointError) as error:
        raise ValueError(
            f"the car of this run (--damper {env_kwargs.get('damper')}) cannot be driven: {error}"
        ) from None
