"""Frequency responses measured in the environment, and the body mode's damping ratio.

A sine road z_r = a sin(2 pi f t) is driven until the response settles; the body
acceleration's Fourier coefficient at f over whole periods of the rest of the run gives the
transmissibility |a_s| / ((2 pi f)^2 a) (the body acceleration over the road's). Any policy
can drive the damper (a constant current by default).

The paper's ANFIS is positively homogeneous of degree one inside its inner training ellipse
(the domain strategy scales the network's force on the ellipse by the elliptic radius), so
a road small enough to keep the damper inside that ellipse gives a response whose shape does
not depend on the amplitude: that is what "small-signal" means here, and why the default
amplitude is 1 mm.

:func:`body_mode_damping` fits one viscous damper (on the damper axis) to such a response, by
least squares on the logarithm of the transmissibility of python-control's frequency
response of :func:`mr_suspension_env.vehicle.linear_state_space`, and returns the damping ratio
of the fitted model's body-mode pole. It is the number that says whether a damper spans a
soft-to-hard range on a vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs.quarter_car import MRQuarterCarEnv
from mr_suspension_env.vehicle import QuarterCarParams, linear_state_space

#: A policy maps an observation (shape (k,)) to an action (shape (1,)).
Policy = Callable[[np.ndarray], Any]


def sine_response(
    frequencies: Sequence[float],
    policy: Policy | float = 0.0,
    amplitude: float = 0.001,
    settle_periods: int = 6,
    measure_periods: int = 6,
    settle_time: float = 3.0,
    **env_kwargs: Any,
) -> FloatArray:
    """Complex body-acceleration transmissibility a_s / (-(2 pi f)^2 z_r) at each frequency.

    ``policy`` is a constant current [A] or a callable from the observation to the action in
    the environment's action mode (``env_kwargs`` go to ``MRQuarterCarEnv``; a float policy
    sets ``action_mode="physical"``). Each frequency runs for at least ``settle_time`` s and
    ``settle_periods`` periods before ``measure_periods`` whole periods are measured.
    """
    if not amplitude > 0:
        raise ValueError(f"amplitude must be > 0 m; got {amplitude}")
    if callable(policy):
        act = policy
    else:
        current = float(policy)
        env_kwargs = {**env_kwargs, "action_mode": "physical"}
        constant = np.array([current], dtype=np.float32)

        def act(_obs: np.ndarray) -> np.ndarray:
            return constant

    dt = env_kwargs.get("control_period", 0.01)
    out = np.empty(len(frequencies), dtype=complex)
    for k, f in enumerate(frequencies):
        n_total, n_measure = sine_schedule(f, dt, settle_periods, measure_periods, settle_time)
        env = MRQuarterCarEnv(
            road="sine",
            road_kwargs={"amplitude": amplitude, "frequency": float(f)},
            episode_length=(n_total + 1) * dt,
            **env_kwargs,
        )
        obs, _ = env.reset(seed=0)
        times, accel = np.empty(n_total), np.empty(n_total)
        for i in range(n_total):
            obs, _, _, _, info = env.step(act(obs))
            times[i], accel[i] = info["time"], info["body_acceleration"]
        out[k] = transmissibility_at(times[-n_measure:], accel[-n_measure:], f, amplitude)
        env.close()
    return out


def sine_schedule(
    frequency: float,
    dt: float,
    settle_periods: int = 6,
    measure_periods: int = 6,
    settle_time: float = 3.0,
) -> tuple[int, int]:
    """Control periods of a sine run at ``frequency`` [Hz]: (all, the measured last ones).
    The run settles for at least ``settle_time`` s and ``settle_periods`` periods, then
    measures ``measure_periods`` whole periods."""
    settle = max(settle_time, settle_periods / frequency)
    n_measure = round(measure_periods / (frequency * dt))
    return math.ceil(settle / dt) + n_measure, n_measure


def transmissibility_at(
    times: FloatArray, accel: FloatArray, frequency: float, amplitude: float
) -> complex | FloatArray:
    """a_s / (-(2 pi f)^2 z_r) from body accelerations sampled at ``times`` over whole periods
    of the road z_r = amplitude sin(2 pi f t): the Fourier coefficient of the acceleration at f.
    ``accel`` may have a trailing axis of cars (one value each)."""
    omega = 2 * math.pi * frequency
    phase = np.exp(-1j * omega * np.asarray(times))
    coefficient = 2 * np.tensordot(phase, accel, axes=(0, 0)) / len(phase) / (-1j)
    return coefficient / (-(omega**2) * amplitude)


class BodyModeFit(NamedTuple):
    """An equivalent viscous damper fitted to a measured transmissibility."""

    damping: float  # N s/m on the damper axis
    damping_ratio: float  # of the fitted linear model's body-mode pole
    frequency: float  # Hz, undamped natural frequency of that pole
    rms_log_error: float  # RMS of ln(measured / fitted transmissibility)


def linear_transmissibility(
    params: QuarterCarParams, damping: float, frequencies: FloatArray
) -> FloatArray:
    """|a_s / (-(2 pi f)^2 z_r)| of the linear quarter car with a viscous damper [N s/m]."""
    import control

    a, b, c, d = linear_state_space(params, damping)
    # input 1 is the road velocity: a_s / z_r = j omega (a_s / v_r)
    system = control.ss(a, b[:, 1:], c[:1], d[:1, 1:])
    omega = 2 * math.pi * np.asarray(frequencies, dtype=float)
    response = system(1j * omega) * (1j * omega)
    return np.abs(np.ravel(response)) / omega**2


def body_mode_damping(
    params: QuarterCarParams, frequencies: FloatArray, transmissibility: FloatArray
) -> BodyModeFit:
    """Fit the damper-axis damping whose linear model best matches ``transmissibility``."""
    import control
    from scipy.optimize import minimize_scalar

    measured = np.abs(np.asarray(transmissibility))
    f = np.asarray(frequencies, dtype=float)

    def misfit(log_c: float) -> float:
        model = linear_transmissibility(params, math.exp(log_c), f)
        return float(np.mean(np.log(measured / model) ** 2))

    best = minimize_scalar(misfit, bounds=(math.log(10.0), math.log(1e6)), method="bounded")
    damping = math.exp(best.x)
    a, _, _, _ = linear_state_space(params, damping)
    wn, zeta, _ = control.damp(control.ss(a, np.zeros((4, 1)), np.eye(4), 0), doprint=False)
    body = int(np.argmin(wn))  # the body mode is the slower one
    return BodyModeFit(
        damping, float(zeta[body]), float(wn[body] / (2 * math.pi)), math.sqrt(best.fun)
    )
