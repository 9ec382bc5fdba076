"""Passive and the classical semi-active laws: skyhook and its family, ADD and SH-ADD.

Each law is written as published, on the package's signs (see
:mod:`mr_suspension_env.controllers.base`): v_s body velocity, v_u wheel velocity, v_rel = v_s -
v_u the suspension velocity, a_s the body acceleration, r the motion ratio. The continuous laws
ask for a force on the body or the wheel, divide it by r to get the damper's force and reach it
through the inverse damper model (:func:`~mr_suspension_env.engine.inverse.current_for_force`);
where that force would have to push rather than resist, they set the least current.

Default gains are those of ``experiments/tune_controllers.py`` for the default vehicle (see
its docstring and ``experiments/results/tuning.md``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from mr_suspension_env.controllers.base import Controller, Readings
from mr_suspension_env.dampers.base import FloatArray


def _positive(name: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0; got {value}")
    return float(value)


class Constant(Controller):
    """Passive: a constant coil current [A] (0 A is the soft damper, 0.8 A the hard one)."""

    def __init__(self, env: Any, current: float = 0.0) -> None:
        super().__init__(env)
        self.value = self._current_level("current", current)

    def current(self, x: Readings) -> FloatArray:
        return np.full(next(iter(x.values())).shape, self.value)

    def parameters(self) -> dict[str, Any]:
        return {"current": self.value}


class _OnOff(Controller):
    """A two-state law: ``on_current`` [A] (the hard state; default :attr:`ON_CURRENT`, the
    tuned value) or the least current."""

    ON_CURRENT: ClassVar[float] = 0.8

    def __init__(self, env: Any, on_current: float | None = None) -> None:
        super().__init__(env)
        on_current = self.ON_CURRENT if on_current is None else on_current
        self.on_current = self._current_level("on_current", on_current)

    def switch(self, x: Readings) -> np.ndarray:
        """Where the law wants the hard state."""
        raise NotImplementedError

    def current(self, x: Readings) -> FloatArray:
        return self.on_off(self.switch(x), self.on_current)

    def parameters(self) -> dict[str, Any]:
        return {"on_current": self.on_current}


class SkyhookOnOff(_OnOff):
    """On-off skyhook (Karnopp, Crosby and Harwood 1974): the hard damper when
    v_s v_rel > 0 (the damper's force then opposes the body's motion), else the soft one."""

    needs: ClassVar[tuple[str, ...]] = ("body_velocity", "suspension_velocity")
    ON_CURRENT = 0.05

    def switch(self, x: Readings) -> np.ndarray:
        return x["body_velocity"] * x["suspension_velocity"] > 0


class Skyhook(Controller):
    """Continuous skyhook: the body force -c_sky v_s (a damper to the sky), where the damper
    can give it (v_s v_rel > 0), through the inverse model. ``c_sky`` [N s/m] at the wheel."""

    needs: ClassVar[tuple[str, ...]] = ("body_velocity", "suspension_velocity",
                                        "suspension_deflection")  # fmt: skip

    def __init__(self, env: Any, c_sky: float = 2000.0) -> None:
        super().__init__(env)
        self.c_sky = _positive("c_sky [N s/m]", c_sky)

    def current(self, x: Readings) -> FloatArray:
        return self.current_for(self.c_sky * x["body_velocity"] / self.ratio, x)

    def parameters(self) -> dict[str, Any]:
        return {"c_sky": self.c_sky}


class Groundhook(Controller):
    """Continuous groundhook (Valasek et al. 1997): the wheel force -c_gnd v_u, for road
    holding, where the damper can give it (-v_u v_rel > 0). ``c_gnd`` [N s/m] at the wheel."""

    needs: ClassVar[tuple[str, ...]] = ("wheel_velocity", "suspension_velocity",
                                        "suspension_deflection")  # fmt: skip

    def __init__(self, env: Any, c_gnd: float = 500.0) -> None:
        super().__init__(env)
        self.c_gnd = _positive("c_gnd [N s/m]", c_gnd)

    def current(self, x: Readings) -> FloatArray:
        # the wheel sees +r F, so the wheel force -c_gnd v_u needs F = -c_gnd v_u / r
        return self.current_for(-self.c_gnd * x["wheel_velocity"] / self.ratio, x)

    def parameters(self) -> dict[str, Any]:
        return {"c_gnd": self.c_gnd}


class HybridSkyGround(Controller):
    """Hybrid skyhook-groundhook (Ahmadian and Pare 2000): the damper force
    c (alpha sigma_sky + (1 - alpha) sigma_gnd) / r, with sigma_sky = v_s where v_s v_rel > 0
    and sigma_gnd = -v_u where -v_u v_rel > 0 (else 0); alpha = 1 is skyhook, 0 groundhook."""

    needs: ClassVar[tuple[str, ...]] = ("body_velocity", "wheel_velocity",
                                        "suspension_velocity", "suspension_deflection")  # fmt: skip

    def __init__(self, env: Any, c: float = 2000.0, alpha: float = 0.9) -> None:
        super().__init__(env)
        self.c = _positive("c [N s/m]", c)
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha must lie in [0, 1]; got {alpha}")
        self.alpha = float(alpha)

    def current(self, x: Readings) -> FloatArray:
        v_s, v_u, v_rel = x["body_velocity"], x["wheel_velocity"], x["suspension_velocity"]
        sky = np.where(v_s * v_rel > 0, v_s, 0.0)
        ground = np.where(-v_u * v_rel > 0, -v_u, 0.0)
        force = self.c * (self.alpha * sky + (1 - self.alpha) * ground) / self.ratio
        return self.current_for(force, x)

    def parameters(self) -> dict[str, Any]:
        return {"c": self.c, "alpha": self.alpha}


class ADD(_OnOff):
    """Acceleration-driven damper (Savaresi, Silani and Bittanti 2005): the hard damper when
    a_s v_rel > 0, else the soft one; comfort-optimal among two-state laws for a body mass
    on a spring and damper. Needs only what a car measures (accelerometer, height sensor)."""

    needs: ClassVar[tuple[str, ...]] = ("body_acceleration", "suspension_velocity")
    ON_CURRENT = 0.2

    def switch(self, x: Readings) -> np.ndarray:
        return x["body_acceleration"] * x["suspension_velocity"] > 0


class SHADD(_OnOff):
    """Mixed skyhook-ADD (Savaresi and Spelta 2007): ADD where a_s^2 > alpha^2 v_s^2 (the
    motion is faster than ``alpha``), on-off skyhook elsewhere; ``alpha`` [rad/s] is the
    crossover between the two."""

    needs: ClassVar[tuple[str, ...]] = ("body_acceleration", "body_velocity",
                                        "suspension_velocity")  # fmt: skip

    ON_CURRENT = 0.3

    def __init__(
        self, env: Any, alpha: float = 2 * math.pi * 0.5, on_current: float | None = None
    ) -> None:
        super().__init__(env, on_current)
        self.alpha = _positive("alpha [rad/s]", alpha)

    def switch(self, x: Readings) -> np.ndarray:
        a_s, v_s, v_rel = x["body_acceleration"], x["body_velocity"], x["suspension_velocity"]
        fast = a_s**2 > (self.alpha * v_s) ** 2
        return np.where(fast, a_s * v_rel > 0, v_s * v_rel > 0)

    def parameters(self) -> dict[str, Any]:
        return {"alpha": self.alpha, **super().parameters()}
