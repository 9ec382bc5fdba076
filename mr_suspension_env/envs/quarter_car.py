"""The Gymnasium quarter-car environment with an MR damper (glue over the physics core)."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs import randomisation
from mr_suspension_env.envs import render as rendering
from mr_suspension_env.envs.batch import QuarterCarBatch
from mr_suspension_env.envs.spec import check_action, config_of, single_spaces


class MRQuarterCarEnv(gym.Env):
    """A quarter car on a road, its MR damper's coil current set at every control step.

    ## Description
    A 2-DOF quarter car (body and wheel, :mod:`mr_suspension_env.vehicle`) rides a road at
    constant speed. The damper force comes from the published ANFIS model of Imaduddin et al.
    (2017) by default (:mod:`mr_suspension_env.dampers`). The agent sets the damper's coil
    current; the coil follows with a 15 ms lag. The goal is ride comfort without hitting the
    bump stops or losing road holding.

    ## Action Space
    ``Box(-1, 1, (1,), float32)`` by default (``action_mode="normalized"``): the command is
    I = 0.4 (a + 1) A, so -1 is 0 A and +1 is 0.8 A. Symmetric, unit-range actions suit
    Stable-Baselines3's Gaussian policies. ``action_mode="physical"`` gives
    ``Box(0, 0.8, (1,), float32)`` in amperes. Out-of-range actions are clipped, flagged in
    ``info["action_clipped"]`` and counted in the episode metrics; NaN or infinite actions
    raise ``ValueError``. The space's own float32 bounds (``float32(0.8)`` is 0.800000012)
    count as the bounds, not as clips.

    ## Observation Space
    ``Box(-inf, inf, (k,), float64)``, each entry a physical value divided by a fixed scale:

    ``observation="sensors"`` (default), what the car's sensors read at the end of the step,
    with white noise and per-episode offsets (:mod:`mr_suspension_env.sensors`;
    ``sensor_noise=False`` reads exactly):

    | # | observation | unit | scale |
    |---|---|---|---|
    | 0 | body vertical acceleration (accelerometer) | m/s^2 | 5 |
    | 1 | wheel vertical acceleration (hub accelerometer) | m/s^2 | 50 |
    | 2 | suspension deflection z_s - z_u (height sensor) | m | 0.05 |
    | 3 | the height sensor's rate, its difference over the step | m/s | 0.5 |
    | 4 | actual coil current (current driver) | A | 0.8 |

    ``observation="full"``, the privileged state for research (the state of
    :func:`mr_suspension_env.vehicle.linear_state_space`, plus the current):

    | # | observation | unit | scale |
    |---|---|---|---|
    | 0 | suspension deflection z_s - z_u | m | 0.05 |
    | 1 | body velocity | m/s | 0.5 |
    | 2 | tyre deflection z_u - z_r | m | 0.01 |
    | 3 | wheel velocity | m/s | 1 |
    | 4 | actual coil current | A | 0.8 |

    ``observation="kalman"`` (7 entries), the Kalman filter's estimate of the state from the
    sensors (:mod:`mr_suspension_env.estimation`, filterpy's filter restarted at every reset):
    the four entries of "full" estimated, then the measured body (scale 5 m/s^2) and wheel
    (50 m/s^2) accelerations and the current (0.8 A). ``observation="privileged"`` has the same
    layout with the true values. ``observation="kalman-wk"`` (13 entries): the seven of
    "kalman", then the six states of the Wk weighting run on the measured body acceleration
    (:class:`mr_suspension_env.weighting.WeightingStates`; zero at a reset), which the comfort
    reward's weighting remembers.

    ## Rewards
    The sum of named, weighted terms (``info["reward_terms"]``, the table ``spec.REWARD_TERMS``),
    each the mean over the control period's sub-steps of -(quantity / reference)^2:
    ``comfort`` (the ISO 2631 Wk-weighted body acceleration, 1 m/s^2, weight 1),
    ``comfort_unweighted`` (the body acceleration, 1 m/s^2, weight 0), ``rattle`` (deflection,
    20 mm, weight 0.3), ``road_holding`` (dynamic tyre load over static load, 30 %, weight 0.3)
    and ``energy`` (coil power over its maximum, not squared, weight 0). A passive car at 0 A on
    the default road collects about -1.25 per step.
    Change weights with ``reward_weights={"energy": 0.1}``.

    ## Starting State
    At rest at static equilibrium, coil off, at the start of a new road realisation (ISO 8608
    roads are shifted to start level).

    ## Episode End
    No termination (nothing ends a drive early); truncation after ``episode_length`` seconds
    (20 s: 2000 steps at 100 Hz), by the environment itself (so ``env.spec.max_episode_steps``
    is None: a shorter ``TimeLimit`` ends the episode before the environment sees it, and
    ``env.unwrapped.episode_metrics()`` gives the metrics so far). The final ``info`` holds
    ``episode_metrics``: ISO 2631-1
    weighted RMS, VDV and comfort label, RMS body acceleration, RMS and maximum deflection,
    RMS dynamic tyre load, lift-offs, bump-stop contacts, mean coil power, the share of time
    the damper was outside its model's trained domain, and the number of clipped actions.

    ## Arguments
    ``gym.make("MRQuarterCar-v0", **kwargs)`` with: ``damper`` ("anfis", "lugre", "linear"
    or a :class:`~mr_suspension_env.dampers.DamperModel`), ``road`` (a name of
    :func:`mr_suspension_env.roads.make_road` or a Road), ``road_class`` ("A".."H" for the
    ISO road, default "C"), ``speed`` [m/s] (20), ``road_kwargs`` (dict for the road),
    ``vehicle`` (a :class:`~mr_suspension_env.vehicle.QuarterCarParams`, or "suv", the
    default, or "compact": :data:`~mr_suspension_env.vehicle.VEHICLES`), ``episode_length``
    [s] (20), ``control_period`` [s] (0.01), ``substeps`` (RK4 steps per control period,
    default: steps of at most 2 ms), ``reward_weights``, ``observation``, ``action_mode``,
    ``sensor_noise`` (True, False, a :class:`~mr_suspension_env.sensors.SensorSpec` or a dict),
    ``preview`` (the road-preview sensor: False, the default, True, a
    :class:`~mr_suspension_env.sensors.PreviewSpec` or a dict; its readings ``road_ahead_j``
    [m, scale 0.05] follow the mode's entries), ``randomise`` (domain randomisation: False,
    the default, True, a :class:`~mr_suspension_env.envs.randomisation.Randomisation` or a
    dict; every episode draws the sprung mass, spring and tyre rates, motion ratio, damper
    force scale and coil lag, the speed and the road class from its documented distributions),
    ``render_mode`` (None or "rgb_array").
    Unknown keywords raise ``TypeError``.

    ## Info
    Every step: ``body_acceleration`` [m/s^2], ``wheel_acceleration`` [m/s^2],
    ``suspension_deflection`` [m], ``tyre_force`` (tyre normal load [N], never negative),
    ``current`` (actual coil current [A]), ``command`` [A], ``damper_force`` [N, damper
    axis], ``out_of_domain`` (True outside the outer training ellipse, where the raw ANFIS
    network is meaningless: the domain strategy's extrapolation is in use), ``domain_excess``
    (the distance from the training ring: above 0 outside the outer ellipse and also inside
    the inner one, where the force is the ring's scaled down, 1 at rest; 0 on the
    ring), ``action_clipped``, ``reward_terms``, ``time`` [s]. With ``randomise``, the reset's
    info and the episode metrics also hold the values the episode drew
    (``randomised_sprung_mass``, ..., ``randomised_road_class``).

    ## Version History
    * v0: initial release.
    """

    #: ``render_fps`` is the control rate (100 at the default period): each instance sets its
    #: own, one frame a step.
    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"],
                                          "render_fps": 100}  # fmt: skip

    #: The action shapes step() takes (a vehicle's environment overrides it).
    action_shapes: ClassVar[tuple[tuple[int, ...], ...]] = ((1,), ())

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self._build(kwargs)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config.control_period)}
        modes = (None, *self.metadata["render_modes"])
        if render_mode not in modes:
            raise ValueError(f"render_mode must be one of {modes}; got {render_mode!r}")
        self.render_mode = render_mode
        self._steps = 0
        self._max_steps = self.config.max_steps
        self._needs_reset = True

    def _build(self, kwargs: dict[str, Any]) -> None:
        """The configuration, the spaces and the batch of the one car (a vehicle's environment
        overrides it)."""
        self.config = config_of(kwargs)
        self.observation_space, self.action_space = single_spaces(self.config)
        self.batch = QuarterCarBatch(self.config, 1)
        self._layout = self.batch.layout

    def _outputs(self, row: FloatArray) -> tuple[float, dict[str, Any]]:
        """The reward and the info of a step from the car's output row."""
        values = row.tolist()
        return values[self._layout.reward], self._layout.info_dict(values)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        super().reset(seed=seed)
        self.batch.reset(0, self.np_random)
        self._steps = 0
        self._needs_reset = False
        info = {"time": 0.0}
        drawn = getattr(self.batch, "drawn", [None])[0]  # the domain randomisation's draws
        if drawn is not None:
            info.update(randomisation.info(drawn))
        if self.render_mode == "human":
            self.render()
        return self.batch.observation_at_rest(0), info

    def step(self, action: Any) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after an episode ends)")
        try:
            row = self.batch.step(check_action(action, self.action_shapes))[0]
        except FloatingPointError:
            self._needs_reset = True  # the car's time has moved on, its step count not
            raise
        reward, info = self._outputs(row)
        self._steps += 1
        truncated = self._steps >= self._max_steps
        if truncated:
            info["episode_metrics"] = self.batch.episode_metrics(0)
            self._needs_reset = True
        if self.render_mode == "human":
            self.render()
        return self.batch.observations()[0], reward, False, truncated, info

    def episode_metrics(self) -> dict[str, Any]:
        """The episode metrics so far (what the last step's ``info["episode_metrics"]`` holds
        at the episode's end), e.g. under a ``TimeLimit`` shorter than ``episode_length``."""
        return self.batch.episode_metrics(0)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the frame; ``human``: the frame shown in a window (which ``step`` and
        ``reset`` also do, as Gymnasium's human mode does), nothing returned."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode ('rgb_array' or 'human'); "
                            "nothing drawn")  # fmt: skip
            return None
        frame = self._frame()
        if self.render_mode == "rgb_array":
            return frame
        self._window = rendering.show(frame, getattr(self, "_window", None),
                                      self.metadata["render_fps"])  # fmt: skip
        return None

    def _frame(self) -> np.ndarray:
        """The car drawn as an RGB array (a vehicle's environment overrides it)."""
        return rendering.draw(self.config, self.batch, 0)

    def close(self) -> None:
        rendering.close(getattr(self, "_window", None))
        self._window = None
        super().close()
