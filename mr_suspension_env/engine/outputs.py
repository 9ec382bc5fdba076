"""The engine's output records: the observation entries of each mode, the reward terms and the
info values, and the columns of the output row they fill.

Each entry names a quantity of :data:`mr_suspension_env.engine.observe.QUANTITIES`;
:func:`mr_suspension_env.engine.params.pack` turns the tables into the index arrays the kernels
gather from. Adding an observation mode, a reward term or an info value made of those
quantities is an edit of a table here (or, at run time, of the dicts themselves, before the
environment is made); a new quantity is one line in
:func:`mr_suspension_env.engine.observe.quantities`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    from mr_suspension_env.sensors import PreviewSpec

#: The state of mr_suspension_env.vehicle.linear_state_space as observation entries.
_STATE = (
    ("suspension_deflection", "m", 0.05),
    ("body_velocity", "m/s", 0.5),
    ("tyre_deflection", "m", 0.01),
    ("wheel_velocity", "m/s", 1.0),
)
_CURRENT = (("current", "A", 0.8),)  # the actual coil current, from the current driver

#: Observation entries per mode: (name, unit, scale). The observation is value / scale.
OBSERVATIONS: dict[str, tuple[tuple[str, str, float], ...]] = {
    # what the car's sensors read (mr_suspension_env.sensors)
    "sensors": (
        ("measured_body_acceleration", "m/s^2", 5.0),
        ("measured_wheel_acceleration", "m/s^2", 50.0),
        ("measured_deflection", "m", 0.05),
        ("measured_deflection_rate", "m/s", 0.5),
        *_CURRENT,
    ),
    "full": (*_STATE, *_CURRENT),
    # the true state and accelerations, for reference controllers (the layout of the Kalman
    # estimate, with the true values)
    "privileged": (
        *_STATE,
        ("body_acceleration", "m/s^2", 5.0),
        ("wheel_acceleration", "m/s^2", 50.0),
        *_CURRENT,
    ),
}
#: Observation modes computed from another mode's observation after the core's step:
#: (entries, the mode the core computes). "kalman": the Kalman estimate of the state from the
#: sensors (mr_suspension_env.estimation), then the measured accelerations and the current.
ESTIMATED_OBSERVATIONS: dict[str, tuple[tuple[tuple[str, str, float], ...], str]] = {
    "kalman": (
        (
            *_STATE,
            ("measured_body_acceleration", "m/s^2", 5.0),
            ("measured_wheel_acceleration", "m/s^2", 50.0),
            *_CURRENT,
        ),
        "sensors",
    ),
}
#: "kalman-wk": the "kalman" entries, then the six states of the Wk weighting run on the
#: measured body acceleration (mr_suspension_env.weighting.WeightingStates, in scipy's controllable
#: canonical form; state j has the unit of m/s^2 times s^j). The comfort reward weighs the
#: body acceleration by Wk, so the reward depends on the filter's memory; this mode gives an
#: agent what the shaped LQR controller feeds back. Scales: powers of ten near each state's
#: RMS at 0 A on the default road.
ESTIMATED_OBSERVATIONS["kalman-wk"] = (
    (
        *ESTIMATED_OBSERVATIONS["kalman"][0],
        *(
            (f"wk_state_{j}", f"m s^{j - 2}", scale)
            for j, scale in enumerate((1e-2, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8), start=1)
        ),
    ),
    "sensors",
)


#: The scale [m] of the road-preview entries (road elevations ahead).
PREVIEW_SCALE = 0.05


def observation_table(
    mode: str, preview: PreviewSpec | None = None
) -> tuple[tuple[str, str, float], ...]:
    """The (name, unit, scale) entries of an observation mode, computed or estimated, and with
    a road-preview sensor (a :class:`~mr_suspension_env.sensors.PreviewSpec`) its readings
    ``road_ahead_0`` (under the wheel) ... ``road_ahead_{points - 1}`` (``horizon`` ahead)
    after them."""
    table = (
        ESTIMATED_OBSERVATIONS[mode][0] if mode in ESTIMATED_OBSERVATIONS else OBSERVATIONS[mode]
    )
    if preview is None:
        return table
    ahead = tuple((f"road_ahead_{j}", "m", PREVIEW_SCALE) for j in range(preview.points))
    return (*table, *ahead)


def core_mode(mode: str) -> str:
    """The observation mode the compiled core computes for ``mode``."""
    return ESTIMATED_OBSERVATIONS[mode][1] if mode in ESTIMATED_OBSERVATIONS else mode


class RewardTerm(NamedTuple):
    """A named reward term: -weight x the mean over the control period's sub-steps of
    (quantity / reference)^2, or of quantity / reference if not ``squared``. ``quantity`` is
    a name of :data:`mr_suspension_env.engine.observe.QUANTITIES`; ``reference`` a value in its
    unit or a function of the EnvConfig that gives one."""

    weight: float
    quantity: str
    reference: float | Callable[[Any], float]
    squared: bool = True


def _largest_coil_power(config: Any) -> float:
    return config.vehicle.coil_resistance * config.damper.current_range[1] ** 2


#: The reward terms by name, with their default weights. Comfort is the benchmark's headline
#: metric, the Wk-weighted body acceleration (its mean square over an episode is a_w^2); the
#: unweighted form is there with weight 0 (``reward_weights={"comfort": 0,
#: "comfort_unweighted": 1}`` swaps them). The weights rank the passive frontier as the
#: benchmark does: on the default ride every constant current's episode reward falls as the
#: current, and with it a_w, rises (experiments/reward_weights.py), while deflection and tyre
#: load still count, so that a policy with less of them at the same comfort earns more.
REWARD_TERMS: dict[str, RewardTerm] = {
    "comfort": RewardTerm(1.0, "weighted_body_acceleration", 1.0),  # 1 m/s^2
    "comfort_unweighted": RewardTerm(0.0, "body_acceleration", 1.0),  # 1 m/s^2
    "rattle": RewardTerm(0.3, "suspension_deflection", 0.02),  # 20 mm
    "road_holding": RewardTerm(0.3, "dynamic_tyre_load", 0.3),  # 30 % of the static load
    "energy": RewardTerm(0.0, "coil_power", _largest_coil_power, squared=False),  # P / P_max
}

#: The info values of every step, quantities of mr_suspension_env.engine.observe; FLAGS are
#: reported as bool.
INFO_KEYS: tuple[str, ...] = (
    "body_acceleration",
    "wheel_acceleration",
    "suspension_deflection",
    "tyre_force",
    "current",
    "command",
    "damper_force",
    "out_of_domain",
    "domain_excess",
    "action_clipped",
    "time",
)
FLAGS = frozenset({"out_of_domain", "action_clipped"})


class OutputTables(NamedTuple):
    """The tables of one configuration as the engine packs them (engine.params.pack)."""

    observation: tuple[tuple[str, float], ...]  # (quantity, scale)
    terms: tuple[tuple[str, float, float, bool], ...]  # (quantity, weight, reference, squared)
    info: tuple[str, ...]


class OutputLayout:
    """The columns of the engine's output row for one configuration: the observation, the
    reward, its terms, then the info values, in the order of the tables. The one declaration
    of the row: :func:`mr_suspension_env.engine.params.pack` packs these columns for the
    kernels' :func:`~mr_suspension_env.engine.period.write_outputs`."""

    def __init__(self, config: Any) -> None:
        """``config``: an :class:`~mr_suspension_env.envs.spec.EnvConfig`."""
        table = OBSERVATIONS[core_mode(config.observation)]
        self.observation_names = tuple(name for name, _, _ in table)
        self.term_names = tuple(REWARD_TERMS)
        self.info_names = INFO_KEYS
        n_obs, n_terms = len(self.observation_names), len(self.term_names)
        self.observation = slice(0, n_obs)
        self.reward = n_obs
        self.terms = slice(n_obs + 1, n_obs + 1 + n_terms)
        self.info = slice(self.terms.stop, self.terms.stop + len(INFO_KEYS))
        self.size = self.info.stop
        self.flags = tuple(name in FLAGS for name in INFO_KEYS)
        self.flag_names = tuple(name for name in INFO_KEYS if name in FLAGS)
        terms = []
        for name, term in REWARD_TERMS.items():
            reference = term.reference(config) if callable(term.reference) else term.reference
            terms.append((term.quantity, config.reward_weights[name], reference, term.squared))
        self.tables = OutputTables(
            tuple((name, scale) for name, _, scale in table),
            tuple(terms),
            INFO_KEYS,
        )

    def info_dict(self, row: list[float]) -> dict[str, Any]:
        """The info of one car from its output row (as a list)."""
        info: dict[str, Any] = dict(zip(self.info_names, row[self.info]))  # noqa: B905
        for name in self.flag_names:
            info[name] = info[name] != 0.0
        info["reward_terms"] = dict(zip(self.term_names, row[self.terms]))  # noqa: B905
        return info
