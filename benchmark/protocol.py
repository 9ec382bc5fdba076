"""The benchmark: every policy on the same roads, against the passive frontier.

The protocol (what ``mr-suspension compare`` runs):

* Road seeds: evaluation uses seeds from :data:`EVALUATION_SEEDS_FROM` (1,000,000) up; tuning
  controllers and training agents use seeds below it, so no evaluation sees a road that a
  policy was tuned or trained on.
* Scenarios (:data:`SCENARIOS`): ISO 8608 class C at 20 m/s (the headline), class B at 30
  m/s, class D at 10 m/s and a 50 mm bump at 10 m/s.
* Policies: the passive frontier (constant currents), the classical controllers reading the
  Kalman estimate from noisy sensors (``observation="kalman"``), LQR on the true state as a
  reference (its name says ``[privileged]``), and any trained agent.
* Paired: all policies of a scenario ride one native vector environment, one car per (policy,
  seed); cars with the same seed see the same road and the same sensor noise. Differences
  against 0 A are taken seed by seed before averaging. Every mean and every change carries
  a 95 % Student-t interval over the seeds.
* The passive frontier of the headline scenario: the mean (comfort C, deflection D, tyre load
  T) of each constant current, C the Wk-weighted RMS body acceleration, D the RMS deflection
  and T the RMS dynamic tyre load. D_f(C) and T_f(C) interpolate linearly between the passive
  points sorted by C, C_f(D) between them sorted by D. A policy with means (C, D, T) has the
  frontier gains 1 - D / D_f(C), 1 - T / T_f(C) (less deflection or tyre load than passive at
  the same comfort) and 1 - C / C_f(D) (better comfort than passive at the same deflection);
  positive beats passive. Outside the frontier's range the nearest end is used and the row
  says so (``outside``). Every constant current lies on the curve, so its gain is 0.
* On the bump (a deterministic road; the seeds vary the sensor noise only) the peak body
  acceleration and the settling time matter more than RMS values: the settling time is the
  time from the wheel reaching the bump until the body acceleration last exceeds
  :data:`SETTLE_FRACTION` of its peak.
* Transmissibility: the body acceleration over the road's on sine roads of
  ``amplitude`` [m] (:func:`mr_suspension_env.frequency.transmissibility_at`), one car per
  policy per frequency.

A policy is anything with ``predict(obs, deterministic=True) -> (action, state)`` working on a
batch, built for an environment by a factory (:class:`Policy`); the controllers of this package
and Stable-Baselines3 models both qualify.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from mr_suspension_env import controllers
from mr_suspension_env.controllers.evaluate import Policy
from mr_suspension_env.controllers.nmpc import TUNED
from mr_suspension_env.controllers.road_ahead import exact_preview
from mr_suspension_env.roads import make_road
from mr_suspension_env.roads.iso8608 import ISO8608_CLASSES
from mr_suspension_env.vehicle.half_car import HalfCarParams

#: The first evaluation road seed; tuning and training seeds lie below it.
EVALUATION_SEEDS_FROM = 1_000_000
#: The most road seeds a run takes: the default compare costs a few seconds of a 2-core
#: machine a seed, so that 10,000 seeds are most of a day; a larger request is refused before
#: anything is allocated (100 million asked for 101 GiB).
MOST_SEEDS = 10_000
#: The passive frontier's constant currents [A].
PASSIVE_CURRENTS = tuple(round(0.1 * k, 1) for k in range(9))
#: The highest speed [m/s] of a scenario (360 km/h): at 1,000 m/s a bump is crossed within the
#: first control period and its settling statistics are empty; a random road at 1e9 m/s asks
#: for a road sampled billions of times a second.
FASTEST = 100.0
#: The length [s] of a bump or pothole run, and the time at least left after the event.
EVENT_EPISODE, SETTLE_TIME = 4.0, 1.0
#: The settling band on the bump: a fraction of the peak body acceleration.
SETTLE_FRACTION = 0.05
#: The metrics of the table, in order, with a short label and the unit they are shown in
#: (value multiplied by the factor).
METRICS: dict[str, tuple[str, str, float]] = {
    "weighted_rms": ("a_w RMS", "m/s^2", 1.0),
    "vdv": ("VDV", "m/s^1.75", 1.0),
    "deflection_rms": ("deflection RMS", "mm", 1e3),
    "deflection_max": ("deflection max", "mm", 1e3),
    "dynamic_tyre_load_rms": ("tyre load RMS", "% static", 100.0),
    "tyre_lift_offs": ("lift-offs", "count", 1.0),
    "bump_stop_contacts": ("bump-stop contacts", "count", 1.0),
    "coil_power_mean": ("coil power", "W", 1.0),
    "out_of_domain_share": ("outside model domain", "%", 100.0),
}
#: Metrics of the bump scenario added to the table.
BUMP_METRICS: dict[str, tuple[str, str, float]] = {
    "peak_body_acceleration": ("peak |a_s|", "m/s^2", 1.0),
    "settling_time": ("settling time", "s", 1.0),
}
#: Sine runs of the transmissibility: settle for 3 periods and at least 2 s, measure 3 periods
#: (the body mode's envelope decays with a time constant of about 1 s at 0 A).
SINE_SCHEDULE = (3, 3, 2.0)
#: The frontier's quantities.
COMFORT, DEFLECTION, TYRE = "weighted_rms", "deflection_rms", "dynamic_tyre_load_rms"
#: Metrics of the half and full car's scenarios added to the table (ISO 2631-1 at the seat;
#: a_w above is the seat's vertical Wk-weighted RMS, the deflection and tyre load the RMS over
#: the corners).
BODY_METRICS: dict[str, tuple[str, str, float]] = {
    "vibration_total_value": ("a_v (vertical, pitch, roll)", "m/s^2", 1.0),
    "pitch_weighted_rms": ("pitch We RMS", "rad/s^2", 1.0),
    "roll_weighted_rms": ("roll We RMS", "rad/s^2", 1.0),
}
#: The vehicles of the scenarios: the quarter car (no prefix), ``half:`` and ``full:``.
CARS = ("quarter", "half", "full")
#: The sides of a one-sided event on the full car (``full:bump-left@10``).
SIDES = ("left", "right")


@dataclass(frozen=True)
class Scenario:
    """A road and speed to evaluate on, on a vehicle. ``road`` is an ISO 8608 class letter or
    the name of a deterministic road (``bump``, ``pothole``); ``car`` one of :data:`CARS`;
    ``side`` a one-sided event's side on the full car (None: both tracks)."""

    road: str
    speed: float
    episode_length: float
    car: str = "quarter"
    side: str | None = None

    @property
    def name(self) -> str:
        prefix = "" if self.car == "quarter" else f"{self.car}:"
        road = self.road if self.side is None else f"{self.road}-{self.side}"
        return f"{prefix}{road}@{self.speed:g}"

    @property
    def random(self) -> bool:
        return self.road in ISO8608_CLASSES

    @property
    def label(self) -> str:
        road = f"ISO 8608 class {self.road}" if self.random else f"a {self.road}"
        if self.side is not None:
            road += f" under the {self.side} wheels"
        car = "" if self.car == "quarter" else f", {self.car} car"
        return f"{road} at {self.speed:g} m/s{car}"

    def env_kwargs(self) -> dict[str, Any]:
        kwargs: dict[str, Any] = {"speed": self.speed, "episode_length": self.episode_length}
        if self.random:
            kwargs |= {"road": "iso8608", "road_class": self.road}
        else:
            kwargs["road"] = self.road
        if self.side is not None:
            kwargs["tracks"] = self.side
        return kwargs


def parse_scenario(text: str, episode_length: float = 20.0) -> Scenario:
    """``C@20`` (ISO 8608 class C at 20 m/s, for ``episode_length`` s), ``bump@10`` or
    ``pothole@10`` (4 s: the event at 0.5 s and the settling after it), on the quarter car; a
    prefix ``half:`` or ``full:`` puts it on the half or full car, and on the full car
    ``bump-left``, ``pothole-right`` (...) lay the event under one side's wheels."""
    car, colon, rest = text.partition(":")
    car = car.strip().lower()
    if not colon:
        car, rest = "quarter", text
    elif car not in CARS[1:]:
        raise ValueError(f"unknown vehicle {car!r} in scenario {text!r}; prefix half: or full:")
    road, sep, speed_text = rest.partition("@")
    road = road.strip()
    road = road.upper() if len(road) == 1 else road.lower()
    event, _, side = road.partition("-")
    try:
        speed = float(speed_text)
    except ValueError:
        speed = math.nan
    if not sep or not (math.isfinite(speed) and 0 < speed <= FASTEST):
        raise ValueError(
            f"a scenario is ROAD@SPEED with a speed in m/s above 0 and at most {FASTEST:g}, "
            f"e.g. C@20; got {text!r}"
        )
    if road in ISO8608_CLASSES:
        return Scenario(road, speed, episode_length, car)
    if event in ("bump", "pothole"):
        if side and (side not in SIDES or car != "full"):
            raise ValueError(
                f"a one-sided {event} is {event}-left or {event}-right on the full car "
                f"(full:{event}-left@10); got {text!r}"
            )
        shape = make_road(event)  # the default event: where it starts and how long it is
        # the rear wheels of the half and full car meet it a wheelbase later
        wheelbase = 0.0 if car == "quarter" else HalfCarParams().wheelbase
        slowest = (shape.start + shape.length + wheelbase) / (EVENT_EPISODE - SETTLE_TIME)
        if speed < slowest:
            raise ValueError(
                f"a {event} scenario needs a speed of at least {slowest:.2f} m/s, so that the "
                f"wheels pass the {event} ({shape.start:g} m ahead) with {SETTLE_TIME:g} s of "
                f"the {EVENT_EPISODE:g} s run left to settle; got {text!r}"
            )
        return Scenario(event, speed, EVENT_EPISODE, car, side or None)
    raise ValueError(
        f"unknown road {road!r} in scenario {text!r}; choose an ISO 8608 class "
        f"{'/'.join(ISO8608_CLASSES)} or bump or pothole"
    )


def parse_scenarios(names: list[str], episode_length: float = 20.0) -> list[Scenario]:
    """The scenarios named (:func:`parse_scenario`), at least one and each once."""
    scenarios = [parse_scenario(name, episode_length) for name in names]
    if not scenarios:
        raise ValueError("--scenarios needs at least one ROAD@SPEED")
    named = [s.name for s in scenarios]
    doubled = sorted({name for name in named if named.count(name) > 1})
    if doubled:
        raise ValueError(f"--scenarios names {', '.join(doubled)} more than once")
    return scenarios


#: The default scenarios; the first is the headline.
SCENARIOS = ("C@20", "B@30", "D@10", "bump@10")


def passive_policies(
    currents: Iterable[float] = PASSIVE_CURRENTS, car: str = "quarter"
) -> list[Policy]:
    """The constant currents; on the half and full car every damper at the current."""
    if car == "quarter":
        return [
            Policy(
                f"{c:.1f} A",
                lambda env, c=c: controllers.Constant(env, c),
                kind="passive",
                parameters={"current": c},
            )
            for c in currents
        ]
    return [
        Policy(f"{c:.1f} A", lambda env, c=c: controllers.PerCorner(env, controllers.Constant,
               current=c), observation="sensors", kind="passive", parameters={"current": c})
        for c in currents
    ]  # fmt: skip


#: The classical controllers by command-line name: (class, keyword arguments). Their gains
#: are the defaults tuned by experiments/tune_controllers.py on seeds 0-15.
CONTROLLERS: dict[str, tuple[type, dict[str, Any]]] = {
    "skyhook-on-off": (controllers.SkyhookOnOff, {}),
    "skyhook": (controllers.Skyhook, {}),
    "groundhook": (controllers.Groundhook, {}),
    "hybrid": (controllers.HybridSkyGround, {}),
    "add": (controllers.ADD, {}),
    "sh-add": (controllers.SHADD, {}),
    "lqr": (controllers.LQR, {}),
    "lqr-continuous": (controllers.LQR, {"mapping": "continuous"}),
    "mpc": (controllers.MPC, {}),
    # reads the road-preview sensor: runs with compare --preview only; horizon and weights
    # tuned by experiments/tune_preview_mpc.py (seeds 0-15, true state)
    "mpc-preview": (
        controllers.MPC,
        {"preview": True, "deflection": 0.0, "tyre_load": 0.03, "force": 0.3},
    ),
    # the nonlinear MPC on the engine's model, with the preview sensor and without it (the road
    # held: what preview is worth); its defaults are the settings tuned for each by
    # experiments/tune_nmpc.py (seeds 0-7, results/tuning_nmpc.md)
    "nmpc-preview": (controllers.NMPC, {"preview": True}),
    "nmpc": (controllers.NMPC, {"preview": False}),
}
#: The controllers of the preview comparison: they run with compare --preview only ("mpc-" and
#: "nmpc-preview" read the road-preview sensor; "nmpc" is the NMPC without it, to show what
#: preview is worth, and plans too long for the default run; the half and full car's
#: "-wheelbase" rows read no look-ahead sensor but the front wheels' road, for the rear).
PREVIEW_CONTROLLERS = ("mpc-preview", "nmpc-preview", "nmpc", "mpc-wheelbase", "nmpc-wheelbase")
#: The reference on the true state (not what a car can measure).
REFERENCE = "lqr"
#: The reference of the preview comparison: the NMPC on the true state with the exact road
#: over its horizon (noiseless readings at every RK4 stage time: :func:`~mr_suspension_env.
#: controllers.road_ahead.exact_preview`), a sensor no car has.
PREVIEW_REFERENCE = "nmpc-preview"
#: The controllers that plan on the engine's adjoint: dampers without internal states only.
ADJOINT_CONTROLLERS = ("nmpc-preview", "nmpc", "nmpc-wheelbase")


def preview_reference() -> Policy:
    """``nmpc-preview [privileged]``: :data:`PREVIEW_REFERENCE` on the true state and the exact
    road of its horizon, at the default environment's nominal step."""
    cls, kwargs = CONTROLLERS[PREVIEW_REFERENCE]
    exact = exact_preview(kwargs.get("horizon", TUNED[True]["horizon"]))
    return Policy(
        f"{PREVIEW_REFERENCE} [privileged]",
        lambda env: cls(env, **kwargs),
        observation="privileged",
        kind="reference",
        env_kwargs={"preview": exact},
    )


def controller_policies(
    names: Iterable[str], reference: bool = True, preview: bool = False
) -> list[Policy]:
    """The named controllers on the Kalman estimate, and (``reference``) LQR on the true
    state; those of the preview comparison (:data:`PREVIEW_CONTROLLERS`) need ``preview``,
    and with ``nmpc-preview`` among them the reference adds its privileged variant
    (:func:`preview_reference`)."""
    names = list(names)
    out = []
    for name in names:
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; choose from {list(CONTROLLERS)}")
        if name in PREVIEW_CONTROLLERS and not preview:
            raise ValueError(f"{name} is a row of the preview comparison: run compare --preview")
        cls, kwargs = CONTROLLERS[name]
        out.append(
            Policy(name, lambda env, cls=cls, kw=kwargs: cls(env, **kw), parameters=dict(kwargs))
        )
    if reference and preview and PREVIEW_REFERENCE in names:
        out.append(preview_reference())
    if reference:
        cls, kwargs = CONTROLLERS[REFERENCE]
        out.append(
            Policy(
                f"{REFERENCE} [privileged]",
                lambda env: cls(env, **kwargs),
                observation="privileged",
                kind="reference",
            )
        )
    return out


#: The body NMPC rows' weights, tuned on the full car (``experiments/tune_body_nmpc.py``, seeds
#: 0-7: results/tuning-body-nmpc.md; their horizons are BodyNMPC's defaults, from there too).
BODY_NMPC = {"deflection": 0.0}
#: The controllers of the half and full car by command-line name: (class, keyword arguments).
#: All read the whole body's Kalman estimate (``observation="kalman-body"``): the quarter
#: car's laws on each corner (``PerCorner``) with gains tuned on the full car
#: (``experiments/tune_controllers.py --car full``, seeds 0-15: results/tuning-full.md), "lqr",
#: the LQR of the whole body (:class:`~mr_suspension_env.controllers.BodyLQR`, its tuned
#: weights), "mpc" and "mpc-preview", its MPC (:class:`~mr_suspension_env.controllers.
#: BodyMPC`, the LQR's weights, 0.1 s), without and with the road ahead of every wheel, and
#: "mpc-wheelbase" with the rear wheels' road from the front wheels' estimate; "nmpc-preview"
#: and "nmpc-wheelbase", the nonlinear MPC of every damper on the engine's body model
#: (:class:`~mr_suspension_env.controllers.BodyNMPC`) with the same two previews.
BODY_CONTROLLERS: dict[str, tuple[type, dict[str, Any]]] = {
    "skyhook-on-off": (controllers.SkyhookOnOff, {"on_current": 0.1}),
    "skyhook": (controllers.Skyhook, {"c_sky": 3000.0}),
    "groundhook": (controllers.Groundhook, {"c_gnd": 500.0}),
    "hybrid": (controllers.HybridSkyGround, {"c": 3000.0, "alpha": 0.9}),
    "add": (controllers.ADD, {"on_current": 0.3}),
    "sh-add": (controllers.SHADD, {"alpha": 2 * math.pi, "on_current": 0.3}),
    "lqr": (controllers.BodyLQR, {}),
    "mpc": (controllers.BodyMPC, {}),
    "mpc-preview": (controllers.BodyMPC, {"preview": True}),
    "mpc-wheelbase": (controllers.BodyMPC, {"preview": "wheelbase"}),
    "nmpc-preview": (controllers.BodyNMPC, {"preview": True, **BODY_NMPC}),
    "nmpc-wheelbase": (controllers.BodyNMPC, {"preview": "wheelbase", **BODY_NMPC}),
}  # fmt: skip
#: The controllers of the whole body (the rest run a quarter-car law on every corner).
WHOLE_BODY = (controllers.BodyLQR, controllers.BodyNMPC)


def body_controller_policies(names: Iterable[str], reference: bool = True,
                             preview: bool = False) -> list[Policy]:  # fmt: skip
    """The named controllers of the half and full car (:data:`BODY_CONTROLLERS`; those of
    :data:`PREVIEW_CONTROLLERS` need ``preview``) and (``reference``) the LQR of the whole
    body on the true state, ``lqr [privileged]``."""
    out = []
    for name in names:
        if name not in BODY_CONTROLLERS:
            raise ValueError(f"unknown controller {name!r} for the half and full car; choose "
                             f"from {list(BODY_CONTROLLERS)}")  # fmt: skip
        if name in PREVIEW_CONTROLLERS and not preview:
            raise ValueError(f"{name} is a row of the preview comparison: run compare --preview")
        cls, kwargs = BODY_CONTROLLERS[name]
        if issubclass(cls, WHOLE_BODY):
            make = lambda env, cls=cls, kw=kwargs: cls(env, **kw)  # noqa: E731
        else:
            make = lambda env, cls=cls, kw=kwargs: controllers.PerCorner(env, cls, **kw)  # noqa: E731
        out.append(Policy(name, make, observation="kalman-body", parameters=dict(kwargs)))
    if reference:
        out.append(Policy(f"{REFERENCE} [privileged]", controllers.BodyLQR,
                          observation="privileged", kind="reference"))  # fmt: skip
    return out
