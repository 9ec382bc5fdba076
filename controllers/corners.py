"""Controllers of the half and the full car (``MRHalfCar-v0``, ``MRFullCar-v0``).

* :class:`PerCorner`: a quarter-car law of :mod:`.semi_active` (or :class:`~.semi_active.
  Constant`) on each corner, on that corner's own readings. A corner's entries of the body
  car's observation are the quarter car's in the same order and scales ("sensors": the body
  and hub accelerometers, the height sensor and its rate, the current; "privileged": the
  deflection, the body's velocity, the tyre deflection, the wheel's velocity, the body's and
  the wheel's accelerations, the current), so each corner's law is the quarter car's, built
  for the
  quarter car of that corner (:meth:`~mr_suspension_env.vehicle.half_car.HalfCarParams.
  quarter_car`: its static share of the body, its spring, tyre and motion ratio).
* :class:`BodyLQR`: LQR on the whole linear body (``control.lqr``, one input a damper:
  :func:`mr_suspension_env.vehicle.half_car.linear_state_space`,
  :func:`~mr_suspension_env.vehicle.full_car.linear_state_space`), on the whole body's
  Kalman estimate ("kalman-body") or the true state ("privileged"), each damper's force
  reached through the inverse damper model.

The laws that need the body's velocity (skyhook, groundhook, hybrid, SH-ADD) read it from
an estimate, "kalman-body" (the filter of the whole body) or "kalman" (a quarter car's filter
on each corner), or from the true state ("privileged"); ADD runs on the sensors.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple

import numpy as np

from mr_suspension_env.controllers.base import Controller, as_action, episode_starts
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import compiled_force, current_for_force
from mr_suspension_env.envs.body_spec import BodyCarConfig, corner_config, observation_names
from mr_suspension_env.envs.spec import EnvConfig
from mr_suspension_env.metrics import SEAT_ROTATION_FACTORS
from mr_suspension_env.vehicle import body
from mr_suspension_env.weighting import WeightingStates, weighting_state_space

#: The body car's modes whose corners' entries are a quarter car's mode: the quarter car's
#: mode of each.
CORNER_MODES = {"sensors": "sensors", "kalman": "kalman", "kalman-body": "kalman",
                "full": "full", "privileged": "privileged"}  # fmt: skip


def body_config(env: Any) -> BodyCarConfig:
    """The configuration of a (possibly wrapped) half or full car environment, single or
    vector, or the configuration itself."""
    if isinstance(env, BodyCarConfig):
        return env
    inner = getattr(env, "unwrapped", env)  # the environment, not its outermost wrapper
    config = getattr(inner, "config", None)
    if not isinstance(config, BodyCarConfig):
        quarter = " (on the quarter car the laws themselves: Skyhook(env), LQR(env), MPC(env))"
        raise TypeError(
            "expected a half or full car environment (gym.make or gym.make_vec of "
            f"'MRHalfCar-v0' or 'MRFullCar-v0') or its BodyCarConfig; got "
            f"{type(inner).__name__}{quarter if isinstance(config, EnvConfig) else ''}"
        )
    return config


def _actions(config: BodyCarConfig, current: FloatArray) -> FloatArray:
    """Coil currents [A] (n, corners) as actions of the environment's action mode."""
    return as_action(current, config.damper.current_range, config.action_mode)


def _batch(observation: Any, size: int, name: str) -> tuple[FloatArray, bool]:
    obs = np.asarray(observation, dtype=float)
    single = obs.ndim == 1
    obs = obs[None] if single else obs
    if obs.ndim != 2 or obs.shape[1] != size:
        raise ValueError(f"{name} expects observations of shape ({size},) or (n, {size}); "
                         f"got {np.shape(observation)}")  # fmt: skip
    if not np.all(np.isfinite(obs)):
        raise ValueError("observations must be finite")
    return obs, single


class PerCorner:
    """``law(corner's quarter-car configuration, **params)`` on every corner of a half or full
    car, each on its corner's readings; ``predict`` as the quarter car's controllers, with
    actions (n, corners)."""

    def __init__(self, env: Any, law: type[Controller], **params: Any) -> None:
        if not (isinstance(law, type) and issubclass(law, Controller)):
            raise TypeError(f"PerCorner runs a quarter-car law on each corner (Constant, "
                            f"SkyhookOnOff, Skyhook, Groundhook, HybridSkyGround, ADD, SHADD); "
                            f"got {law!r} (the whole body's: BodyLQR, BodyMPC)")  # fmt: skip
        self.config = config = body_config(env)
        if config.observation not in CORNER_MODES:
            raise ValueError(f"PerCorner reads the modes {list(CORNER_MODES)}; got "
                             f"{config.observation!r}")  # fmt: skip
        self.size = len(observation_names(config))
        self.law = law
        try:
            self.laws = self._laws(config, config.observation, params)
        except ValueError as error:  # the quarter car's message names the quarter car's modes
            fits = [mode for mode in CORNER_MODES if self._fits(config, mode, params)]
            if not fits:  # not the mode: the parameters
                raise
            what = str(error).split("; the observation modes")[0]
            raise ValueError(f"{what}; the half and full car's modes it runs on: "
                             f"{fits}") from None  # fmt: skip

    def _laws(self, config: BodyCarConfig, mode: str, params: dict[str, Any]) -> list:
        quarter = CORNER_MODES[mode]
        return [self.law(corner_config(config, c, quarter), **params)
                for c in range(config.corners)]  # fmt: skip

    def _fits(self, config: BodyCarConfig, mode: str, params: dict[str, Any]) -> bool:
        try:
            self.law(corner_config(config, 0, CORNER_MODES[mode]), **params)
        except ValueError:
            return False
        return True

    def reset(self) -> None:
        for law in self.laws:
            law.reset()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        obs, single = _batch(observation, self.size, f"PerCorner({self.law.__name__})")
        currents = np.empty((obs.shape[0], len(self.laws)))
        width = len(self.laws[0].names)  # a corner's entries
        for c, law in enumerate(self.laws):
            part = obs[:, c * width : (c + 1) * width]
            currents[:, c] = law.predict(part, episode_start=episode_start)[0][:, 0]
        action = _actions(self.config, currents)
        return (action[0] if single else action), state

    def parameters(self) -> dict[str, Any]:
        return self.laws[0].parameters()

    def __repr__(self) -> str:
        return f"PerCorner({self.law.__name__}, {self.parameters()})"


#: The references of the body LQR's cost: accelerations [m/s^2], deflection [m], tyre load
#: [of the static], force [N] (the quarter car LQR's).
REFERENCES = {"comfort": 1.0, "deflection": 0.02, "tyre_load": 0.3, "force": 1e3}


class Design(NamedTuple):
    gain: FloatArray  # K of F = -K x (corners, states)
    a: FloatArray  # the linear body with the damper forces as its inputs
    b: FloatArray
    q: FloatArray  # the cost x^T Q x + 2 x^T N F + F^T R F
    r: FloatArray
    n: FloatArray


#: The design's discount [1/s]. The full car's state has eight corner positions for seven
#: degrees of freedom: their redundant combination, the road's warp (the four corners'
#: deflection plus tyre deflection, signs + - - +), is a mode at 0 that no damper moves and
#: that the cost sees, so the undiscounted problem has no stabilising solution. Discounting
#: by a rate far below the car's (a decay over eleven days) makes it well posed; the gain is
#: the limit of a vanishing discount (tested).
DISCOUNT = 1e-6


def comfort_signals(config: BodyCarConfig) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The comfort signals s = Cs x + Ds F of the linear body (``linear_state_space``'s state
    x, the damper forces F): the seat's vertical acceleration, then the pitch and roll
    accelerations times ISO 2631-1's seat factors [m/s^2]; and S (k, k) that makes them
    from the body's accelerations (heave, pitch, roll), s = S q''."""
    n, k = config.corners, config.coordinates
    _, _, c, d = config.linear_state_space()
    seat = body.pack(config.vehicle)[body.BODY.seat : body.BODY.seat + k]
    factors = np.array([1.0, SEAT_ROTATION_FACTORS["pitch"], SEAT_ROTATION_FACTORS["roll"]])[:k]
    signals = np.vstack([seat, np.diag(factors)[1:]])
    return signals @ c[:k], signals @ d[:k, :n], signals


#: The weighting of each comfort signal in the shaped cost: Wk on the seat's vertical
#: acceleration, We on pitch and roll (ISO 2631-1).
WEIGHTINGS = ("Wk", "We", "We")


def design(config: BodyCarConfig, deflection: float, tyre_load: float, force: float,
           shaped: bool = True, discount: float = DISCOUNT) -> Design:  # fmt: skip
    """The LQR of the linear body with the damper forces as inputs: the cost weighs the comfort
    signals (:func:`comfort_signals`; with ``shaped``, each through its ISO 2631-1 weighting,
    :data:`WEIGHTINGS`, whose states then augment the state), each corner's deflection and
    dynamic tyre load and damper force, on the state of ``linear_state_space``, discounted by
    ``discount`` [1/s] (:data:`DISCOUNT`). The weightings leave out their 100 Hz band limit
    (above the control rate's Nyquist frequency), as the quarter car's shaped LQR does."""
    import control
    from scipy.linalg import block_diag

    n, k = config.corners, config.coordinates
    a, b, c, d = config.linear_state_space()
    b_f = b[:, :n]
    cs, ds, _ = comfort_signals(config)
    if shaped:  # w_j' = A_j w_j + B_j s_j, weighted s_j = C_j w_j + D_j s_j
        stages = [weighting_state_space(WEIGHTINGS[j]) for j in range(k)]
        a_w = block_diag(*(stage[0] for stage in stages))
        b_w = block_diag(*(stage[1] for stage in stages))
        c_w = block_diag(*(stage[2] for stage in stages))
        d_w = block_diag(*(stage[3] for stage in stages))
        a = np.block([[a, np.zeros((a.shape[0], a_w.shape[0]))], [b_w @ cs, a_w]])
        b_f = np.vstack([b_f, b_w @ ds])
        cs, ds = np.hstack([d_w @ cs, c_w]), d_w @ ds
    pad = np.zeros((n, a.shape[0] - c.shape[1]))
    static = np.array(config.axles.static_tyre_load).repeat(n // 2)[:, None]
    # performance outputs z = Cz x + Dz F, each over its reference
    tyre = REFERENCES["tyre_load"] * static
    cz = np.vstack([cs / REFERENCES["comfort"],
                    np.hstack([c[k : k + n], pad]) / REFERENCES["deflection"],
                    np.hstack([c[k + 2 * n :], pad]) / tyre])  # fmt: skip
    dz = np.vstack([ds / REFERENCES["comfort"], np.zeros((n, n)), d[k + 2 * n :, :n] / tyre])
    weights = np.diag([1.0] * k + [deflection] * n + [tyre_load] * n)
    q = cz.T @ weights @ cz
    cross = cz.T @ weights @ dz
    r = dz.T @ weights @ dz + force / REFERENCES["force"] ** 2 * np.eye(n)
    gain, _, _ = control.lqr(a - discount * np.eye(a.shape[0]), b_f, q, r, cross)
    return Design(np.asarray(gain), a, b_f, q, r, cross)


class BodyLQR:
    """LQR on the linear half or full car, on the whole body's Kalman estimate
    (``observation="kalman-body"``) or the true state (``"privileged"``, ``"full"``), each
    damper's desired force F* reached as the quarter car's LQR reaches it (``mapping``):
    ``"continuous"`` (the default) through the inverse damper model where F* resists the
    damper's motion, the least current elsewhere; ``"clipped"`` (clipped-optimal, Dyke et al.
    1996) the largest current where (F* - F) F > 0, F the damper's force now at the measured
    motion and current, the least elsewhere. ``deflection``, ``tyre_load`` and ``force`` weigh
    the cost's terms against comfort (left out, the weights tuned on the full car for the
    cost, :attr:`TUNED`; the half car takes them too). ``shaped`` (the default) weighs the
    comfort signals through ISO 2631-1 Wk and We (:func:`design`); the controller runs the
    weightings on board, on the comfort signals made from the corners' body accelerations
    (measured on "kalman-body", true on "privileged"; "full" has none: ``shaped=False``
    there), one set of filter states per car, reset by :meth:`reset` and ``episode_start``.
    The measured accelerations carry the sensors' offsets: the weightings' outputs reject a
    constant one, their states do not, so an offset of 0.05 m/s^2 (the default sensors')
    leaves a steady error of the order of 10 N in the desired forces, as in the quarter car's
    shaped LQR."""

    MAPPINGS = ("continuous", "clipped")
    #: the modes that hold the whole state: the body filter's estimate and the true state
    MODES = ("kalman-body", "privileged", "full")
    #: the corners' body accelerations the shaped cost's weightings run on, per mode
    ACCELERATIONS: ClassVar[dict[str, str]] = {"kalman-body": "measured_body_acceleration",
                                               "privileged": "body_acceleration"}  # fmt: skip

    #: Weights found by experiments/tune_body_lqr.py on the full car (continuous mapping),
    #: shaped and unshaped: results/tuning-body-lqr.md.
    TUNED: ClassVar[dict[bool, dict[str, float]]] = {
        True: {"deflection": 0.1, "tyre_load": 0.1, "force": 0.1},
        False: {"deflection": 0.0, "tyre_load": 0.1, "force": 0.1},
    }

    def __init__(self, env: Any, deflection: float | None = None, tyre_load: float | None = None,
                 force: float | None = None, mapping: str = "continuous",
                 shaped: bool = True) -> None:  # fmt: skip
        self.config = config = body_config(env)
        tuned = self.TUNED[bool(shaped)]
        deflection = tuned["deflection"] if deflection is None else deflection
        tyre_load = tuned["tyre_load"] if tyre_load is None else tyre_load
        force = tuned["force"] if force is None else force
        if config.observation not in self.MODES:
            raise ValueError(f"{type(self).__name__} reads the whole state, estimated or true: "
                             f"observation one of {list(self.MODES)}; got "
                             f"{config.observation!r}")  # fmt: skip
        if shaped and config.observation not in self.ACCELERATIONS:
            raise ValueError(f"the shaped {type(self).__name__} weighs accelerations the "
                             f"observation {config.observation!r} lacks: use one of "
                             f"{list(self.ACCELERATIONS)}, or shaped=False")  # fmt: skip
        if mapping not in self.MAPPINGS:
            raise ValueError(f"mapping must be one of {self.MAPPINGS}; got {mapping!r}")
        self.mapping = mapping
        for name, value in (("deflection", deflection), ("tyre_load", tyre_load)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} weight must be finite and >= 0; got {value}")
        if not (math.isfinite(force) and force > 0):
            raise ValueError(f"force weight must be finite and > 0; got {force}")
        self.weights = {"deflection": deflection, "tyre_load": tyre_load, "force": force}
        self.shaped = bool(shaped)
        self.design = design(config, shaped=self.shaped, **self.weights)
        self.gain = self.design.gain
        self._entries = observation_names(config)
        names = [name for name, _, _ in self._entries]
        self.size, n = len(names), config.corners
        self.scales = np.array([scale for _, _, scale in self._entries])
        self.lo, self.hi = config.damper.current_range
        corner = config.corner_names

        def cols(entry: str) -> list[int]:
            return [names.index(f"{c}_{entry}") for c in corner]

        rates = ["heave_velocity", "pitch_rate", "roll_rate"][: config.coordinates]
        # the state of linear_state_space: deflections, body rates, tyre deflections, wheels
        rate_columns = [names.index(r) for r in rates]
        self.state_columns = np.array(
            [
                *cols("suspension_deflection"),
                *rate_columns,
                *cols("tyre_deflection"),
                *cols("wheel_velocity"),
            ]
        )
        self.body_velocity = np.array(cols("body_velocity"))
        self.wheel_velocity = np.array(cols("wheel_velocity"))
        self.current_columns = np.array(cols("current"))
        self.ratio = np.array(config.axles.motion_ratio).repeat(n // 2)
        if self.shaped:
            # the comfort signals from the corners' body accelerations: the body's
            # accelerations by least squares (the full car's four corners hold three), then S
            _, _, signals = comfort_signals(config)
            self.to_signals = signals @ np.linalg.pinv(config.levers)
            self.acceleration_columns = np.array(cols(self.ACCELERATIONS[config.observation]))
        self._weighted: list[WeightingStates] | None = None

    def reset(self) -> None:
        """Forget the weighting filters' states (a new episode for every car)."""
        self._weighted = None

    def state(self, values: FloatArray, episode_start: Any = None) -> FloatArray:
        """The design's state (cars, n) from observations in physical units: the linear
        body's and, shaped, the weighting filters' states, advanced by one period with the
        comfort signals read now (the measured or true corner accelerations)."""
        x = values[:, self.state_columns]
        if not self.shaped:
            return x
        cars = values.shape[0]
        if self._weighted is None or self._weighted[0].x.shape[0] != cars:
            period = self.config.control_period
            self._weighted = [WeightingStates(period, cars, WEIGHTINGS[j])
                              for j in range(self.to_signals.shape[0])]  # fmt: skip
        elif episode_start is not None:
            for states in self._weighted:
                states.reset(episode_starts(episode_start, values.shape[0]))
        signals = values[:, self.acceleration_columns] @ self.to_signals.T
        return np.hstack([x, *(states.update(signals[:, j])
                               for j, states in enumerate(self._weighted))])  # fmt: skip

    def damper_motion(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Each damper's displacement [m] and velocity [m/s] (cars, corners) from observations
        in physical units."""
        n = self.config.corners
        d = values[:, self.state_columns[:n]] * self.ratio
        v = (values[:, self.body_velocity] - values[:, self.wheel_velocity]) * self.ratio
        return d, v

    def desired_force(self, values: FloatArray, episode_start: Any = None) -> FloatArray:
        """F* = -K x [N, damper axis] (cars, corners) from observations in physical units
        (advances the weighting filters' states)."""
        return -(self.state(values, episode_start) @ self.gain.T)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        obs, single = _batch(observation, self.size, type(self).__name__)
        if episode_start is not None:
            episode_starts(episode_start, obs.shape[0])  # one a car, or a ValueError
        values = obs * self.scales
        wanted = self.desired_force(values, episode_start)
        d, v = self.damper_motion(values)
        damper, lo, hi = self.config.damper, self.lo, self.hi
        if self.mapping == "clipped":
            measured = np.clip(values[:, self.current_columns], lo, hi).reshape(-1, 1)
            now = compiled_force(damper)(np.ascontiguousarray(d.ravel()),
                                         np.ascontiguousarray(v.ravel()), measured,
                                         None)[:, 0].reshape(wanted.shape)  # fmt: skip
            current = np.where((wanted - now) * now > 0, hi, lo)
        else:
            current = np.full(wanted.shape, lo)
            passive = wanted * v > 0
            if passive.any():
                current[passive] = current_for_force(damper, wanted[passive], d[passive],
                                                     v[passive])  # fmt: skip
        action = _actions(self.config, current)
        return (action[0] if single else action), state

    def parameters(self) -> dict[str, Any]:
        return {**self.weights, "mapping": self.mapping, "shaped": self.shaped}
