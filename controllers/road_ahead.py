"""What a controller knows of the road ahead from the road-preview sensor
(:class:`~mr_suspension_env.sensors.PreviewSpec`): the road over a plan's horizon from one
look's readings (:func:`road_from_readings`) or from every reading so far
(:class:`RoadMemory`), the road held without preview (:func:`road_held`), and the exact
road's sensor of the privileged NMPC (:func:`exact_preview`). Used by
:mod:`mr_suspension_env.controllers.nmpc`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs.spec import EnvConfig, make_config
from mr_suspension_env.sensors import MAX_POINTS, PreviewSpec

# scipy's interpolate is imported where it is used, as in the NMPC's module.


def exact_preview(horizon: float, config: EnvConfig | None = None) -> PreviewSpec:
    """The preview sensor that gives a plan of ``horizon`` [s] the road as the engine drives it
    (what ``nmpc-preview [privileged]`` reads): noiseless readings at every RK4 stage time of
    ``config``'s nominal step (default: the default environment's), every half step, so that
    the spline through them passes through the engine's road at each stage (its velocity
    there is the spline's, which the default car's undamped tyre does not feel)."""
    config = config or make_config()
    half_step = config.control_period / config.substeps / 2
    points = round(seconds("horizon", horizon) / half_step) + 1
    if not 2 <= points <= MAX_POINTS:
        raise ValueError(
            f"the exact preview of {horizon} s takes {points} readings (one every "
            f"{half_step:g} s); a preview sensor takes 2 to {MAX_POINTS}: a horizon from "
            f"{half_step:g} to {(MAX_POINTS - 1) * half_step:g} s"
        )
    return PreviewSpec(horizon=(points - 1) * half_step, points=points, noise=0.0)


def seconds(name: str, value: Any) -> float:
    """A finite time [s] > 0, or a ValueError naming ``name``."""
    if isinstance(value, bool) or not (
        isinstance(value, int | float | np.integer | np.floating) and math.isfinite(value)
        and value > 0
    ):  # fmt: skip
        raise ValueError(f"{name} must be a finite time > 0 [s]; got {value!r}")
    return float(value)


def road_from_readings(
    readings: FloatArray, ahead: FloatArray, times: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The road's elevation [m] and velocity [m/s] (cars, *times.shape) at ``times`` [s] from
    now, from preview ``readings`` (cars, points) [m] taken ``ahead`` [s] (points,): a cubic
    spline through the readings (not-a-knot), held at the last reading beyond them."""
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(ahead, readings, axis=1)
    t = np.minimum(times.ravel(), ahead[-1])
    z = spline(t)
    v = np.where(times.ravel() <= ahead[-1], spline(t, 1), 0.0)
    shape = (readings.shape[0], *times.shape)
    return z.reshape(shape), v.reshape(shape)


def road_held(cars: int, times: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The road held at its present height over ``times``: elevation and velocity zero
    (cars, *times.shape) on the datum of the wheel's present road."""
    zero = np.zeros((cars, *times.shape))
    return zero, zero.copy()


class RoadMemory:
    """What the preview readings of N cars have told them of the road ahead: every reading
    put on a grid of times ``spacing`` apart (from each car's episode start) and averaged
    with the earlier readings of the same point. The default sensor reads every 25 ms ahead
    once a 10 ms period, so its readings fall on a 5 ms grid, and a point near the wheel has
    been read about ten times by the time the wheel meets it: the memory reads the road five
    times finer than one look and with about a third of its noise.

    The grid's spacing is the greatest common divisor of the control period and the readings'
    spacing (on a 0.1 ms grid, and no finer than that); a reading off the grid goes to the
    nearest node."""

    def __init__(self, spec: PreviewSpec, period: float, cars: int) -> None:
        tick = 1e-4
        apart = spec.horizon / (spec.points - 1)
        if apart < tick:
            raise ValueError(
                f"the road memory needs preview readings at least {tick:g} s apart; this sensor "
                f"reads every {apart:g} s (NMPC(memory=False) plans on its readings alone)"
            )
        self.spacing = tick * math.gcd(round(period / tick), round(apart / tick))
        self.spec = spec
        self.nodes = math.ceil(spec.horizon / self.spacing) + 3
        self._sum = np.zeros((cars, self.nodes))
        self._count = np.zeros((cars, self.nodes))
        self._node = np.full((cars, self.nodes), -1)  # the grid node each slot holds

    def forget(self, cars: np.ndarray | slice) -> None:
        self._sum[cars], self._count[cars], self._node[cars] = 0.0, 0.0, -1

    def add(self, times: FloatArray, readings: FloatArray) -> None:
        """Remember the readings (cars, points) [m] the cars took at their times (cars,) [s]."""
        node = np.rint((times[:, None] + self.spec.times) / self.spacing).astype(int)
        slot = node % self.nodes
        car = np.arange(len(times))[:, None]
        stale = self._node[car, slot] != node
        self._sum[car, slot] = np.where(stale, 0.0, self._sum[car, slot]) + readings
        self._count[car, slot] = np.where(stale, 0.0, self._count[car, slot]) + 1.0
        self._node[car, slot] = node

    def road(
        self, cars: np.ndarray, times: FloatArray, ahead: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The road's elevation [m] and velocity [m/s] (cars, *ahead.shape) at ``ahead`` [s]
        from the times (cars,) of ``cars``: a cubic spline through the remembered points from
        now to the sensor's horizon (:func:`road_from_readings`)."""
        first = np.rint(times / self.spacing).astype(int)
        z, v = np.empty((len(cars), *ahead.shape)), np.empty((len(cars), *ahead.shape))
        span = np.arange(self.nodes - 2)
        for k, (car, start) in enumerate(zip(cars, first, strict=True)):
            node = start + span
            slot = node % self.nodes
            known = self._node[car, slot] == node
            if known.sum() < 2:
                raise ValueError(
                    f"the road memory of car {car} holds {known.sum()} reading(s) ahead: it "
                    "learns the road from predict, called every control period"
                )
            value = self._sum[car, slot[known]] / self._count[car, slot[known]]
            at = (node[known] - start) * self.spacing
            z[k], v[k] = road_from_readings(value[None], at, ahead)
        return z, v
