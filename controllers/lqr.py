"""LQR for the quarter car, mapped to the semi-active damper.

The plant is :func:`mr_suspension_env.vehicle.linear_state_space` with the whole damper force
F [N, damper axis] as the control input (damping 0): states x = (d, v_s, z_u - z_r, v_u). The
cost is

    J = integral of (a_c / 1 m/s^2)^2 + q_d (d / 20 mm)^2 + q_t ((N - N_0) / 0.3 N_0)^2
                    + q_f (F / 1 kN)^2 dt

with a_c the body acceleration or, with ``shaped=True`` (the default), the body acceleration
weighted by ISO 2631-1 Wk, the benchmark's comfort metric: the state is augmented with the
states of Wk's weighting stages (high pass, acceleration-velocity transition, upward step;
the 100 Hz band limit lies above the control rate's Nyquist frequency and is left out).
The body acceleration depends on F directly (a_s = C x + D F), so the cost has the cross term
N; :func:`design` hands Q, R and N to ``control.lqr``. The controller runs the Wk stages
on the measured body acceleration itself (:class:`mr_suspension_env.weighting.WeightingStates`:
exactly discretised, zero-order hold at the control period), one filter state per car.

The desired force F* = -K x reaches the damper in one of two ways:

* ``mapping="clipped"``: clipped-optimal control (Dyke, Spencer, Sain and Carlson 1996): the
  largest current where (F* - F) F > 0, the least elsewhere, with F the damper's force now,
  from the damper model at the measured motion and coil current;
* ``mapping="continuous"``: the current whose force is nearest F* through the inverse model
  where F* resists the damper's motion, the least current elsewhere.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple

import numpy as np

from mr_suspension_env.controllers.base import Controller, Readings
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import compiled_force
from mr_suspension_env.vehicle import QuarterCarParams, linear_state_space
from mr_suspension_env.weighting import WeightingStates, weighting_state_space

STATE = ("suspension_deflection", "body_velocity", "tyre_deflection", "wheel_velocity")
#: The references of the cost's terms: comfort [m/s^2], deflection [m], tyre load [N_0], F [N].
REFERENCES = {"comfort": 1.0, "deflection": 0.02, "tyre_load": 0.3, "force": 1e3}


class Design(NamedTuple):
    gain: FloatArray  # K of u = -K x (1, n_states)
    a: FloatArray  # the (augmented) plant with the damper force as its input
    b: FloatArray
    q: FloatArray
    r: FloatArray
    n: FloatArray


def design(
    vehicle: QuarterCarParams,
    deflection: float,
    tyre_load: float,
    force: float,
    shaped: bool = True,
) -> Design:
    """The LQR gain for the weights (see the module docstring) on ``vehicle``."""
    import control

    a, b, c, d = linear_state_space(vehicle, 0.0)
    a_u, b_u = a, b[:, :1]
    c_acc, d_acc = c[:1], d[:1, :1]
    if shaped:
        aw, bw, cw, dw = weighting_state_space()
        nw = aw.shape[0]
        a_u = np.block([[a, np.zeros((4, nw))], [bw @ c_acc, aw]])
        b_u = np.vstack([b[:, :1], bw @ d_acc])
        c_acc = np.hstack([dw @ c_acc, cw])
        d_acc = dw @ d_acc
    size = a_u.shape[0]
    pad = np.zeros((1, size - 4))
    static = vehicle.static_tyre_load
    # performance outputs z = Cz x + Dz F, each divided by its reference
    cz = np.vstack([
        c_acc / REFERENCES["comfort"],
        np.hstack([c[1:2], pad]) / REFERENCES["deflection"],
        np.hstack([c[3:4], pad]) / (REFERENCES["tyre_load"] * static),
    ])  # fmt: skip
    dz = np.vstack([d_acc / REFERENCES["comfort"], [[0.0]], [[0.0]]])
    weights = np.diag([1.0, deflection, tyre_load])
    q = cz.T @ weights @ cz
    n = cz.T @ weights @ dz
    r = dz.T @ weights @ dz + force / REFERENCES["force"] ** 2
    gain, _, _ = control.lqr(a_u, b_u, q, r, n)
    return Design(np.asarray(gain), a_u, b_u, q, r, n)


class LQR(Controller):
    """LQR on the linear quarter car, mapped to the MR damper (see the module docstring).
    ``deflection``, ``tyre_load`` and ``force`` weigh the cost's terms against comfort;
    left out, they take the tuned values of the mapping (:attr:`TUNED`)."""

    #: Weights found by experiments/tune_controllers.py for each mapping (shaped cost).
    TUNED: ClassVar[dict[str, dict[str, float]]] = {
        "clipped": {"deflection": 0.0, "tyre_load": 0.1, "force": 1.0},
        "continuous": {"deflection": 0.03, "tyre_load": 0.3, "force": 0.3},
    }

    def __init__(
        self,
        env: Any,
        deflection: float | None = None,
        tyre_load: float | None = None,
        force: float | None = None,
        shaped: bool = True,
        mapping: str = "clipped",
    ) -> None:
        if mapping not in self.TUNED:
            raise ValueError(f"mapping must be 'clipped' or 'continuous'; got {mapping!r}")
        tuned = self.TUNED[mapping]
        deflection = tuned["deflection"] if deflection is None else deflection
        tyre_load = tuned["tyre_load"] if tyre_load is None else tyre_load
        force = tuned["force"] if force is None else force
        for name, value in (("deflection", deflection), ("tyre_load", tyre_load)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} weight must be finite and >= 0; got {value}")
        if not (math.isfinite(force) and force > 0):
            raise ValueError(f"force weight must be finite and > 0; got {force}")
        self.shaped, self.mapping = bool(shaped), mapping
        self.weights = {"deflection": float(deflection), "tyre_load": float(tyre_load),
                        "force": float(force)}  # fmt: skip
        super().__init__(env)
        self.design = design(self.vehicle, shaped=self.shaped, **self.weights)
        self.gain = self.design.gain[0]
        self._wk: WeightingStates | None = None

    @property
    def needs(self) -> tuple[str, ...]:  # type: ignore[override]
        extra = ("body_acceleration",) if self.shaped else ()
        return (*STATE, "suspension_velocity", "current", *extra)

    def reset(self) -> None:
        self._wk = None

    def _restart(self, cars: np.ndarray) -> None:
        if self._wk is not None and cars.shape[0] == self._wk.x.shape[0]:
            self._wk.reset(cars)

    def state(self, x: Readings) -> FloatArray:
        """The design's state (cars, n) of each car: :data:`STATE` and, shaped, the Wk states
        run on the measured body acceleration (advanced by one period)."""
        state = np.stack([x[name] for name in STATE], axis=1)
        if self.shaped:
            accel = x["body_acceleration"]
            if self._wk is None or self._wk.x.shape[0] != accel.shape[0]:
                self._wk = WeightingStates(self.config.control_period, accel.shape[0])
            state = np.hstack([state, self._wk.update(accel)])
        return state

    def desired_force(self, x: Readings) -> FloatArray:
        """F* = -K x [N, damper axis] for each car (advances the Wk filter states)."""
        return -(self.state(x) @ self.gain)

    def current(self, x: Readings) -> FloatArray:
        wanted = self.desired_force(x)
        if self.mapping == "continuous":
            return self.current_for(wanted, x)
        d, v = self.damper_motion(x)
        # the force now, at the measured current and the sliding state (the compiled force)
        now = compiled_force(self.damper)(d, v, np.clip(x["current"], self.lo, self.hi)[:, None],
                                          None)[:, 0]  # fmt: skip
        return self.on_off((wanted - now) * now > 0)

    def parameters(self) -> dict[str, Any]:
        return {**self.weights, "shaped": self.shaped, "mapping": self.mapping}
