"""The half and the full car's environments: ``gym.make("MRHalfCar-v0")`` and
``gym.make("MRFullCar-v0")`` (and ``gym.make_vec`` of both, the native vector environment),
the quarter car's environments over :class:`~mr_suspension_env.envs.body_batch.BodyCarBatch`;
their documentation is :class:`MRBodyCarEnv`'s. The arguments are
:func:`~mr_suspension_env.envs.body_spec.make_body_config`'s."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine import body_records as bp
from mr_suspension_env.envs import render as rendering
from mr_suspension_env.envs.body_batch import BodyCarBatch
from mr_suspension_env.envs.body_spec import body_config_of, body_spaces
from mr_suspension_env.envs.quarter_car import MRQuarterCarEnv
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv


class MRBodyCarEnv(MRQuarterCarEnv):
    """A half or a full car on a road, each corner's MR damper coil current set at every step.

    ## Description
    ``MRHalfCar-v0``: the pitch plane, a body with heave and pitch on a front and a rear corner
    (:class:`~mr_suspension_env.vehicle.half_car.HalfCarParams`: one side of the quarter car's
    SUV). ``MRFullCar-v0``: the body with heave, pitch and roll on four corners (front left,
    front right, rear left, rear right; :class:`~mr_suspension_env.vehicle.full_car.
    FullCarParams`), optional anti-roll bars. Every corner is the quarter car's suspension with
    its own damper (the same model: ANFIS by default, LuGre, linear or a user's), its own coil
    and coil lag and its own damper states (:mod:`mr_suspension_env.vehicle.body`). The rear
    wheels run on the front wheels' road a wheelbase later (the same realisation); the full
    car's left and right tracks are two correlated ISO 8608 profiles
    (:mod:`mr_suspension_env.roads.tracks`).

    ## Action Space
    ``Box(-1, 1, (corners,), float32)`` (``action_mode="normalized"``: I = 0.4 (a + 1) A per
    coil) or ``Box(0, 0.8, (corners,), float32)`` in amperes (``"physical"``), the corners in
    the order of the vehicle (front, rear; or front left, front right, rear left, rear right).
    Out-of-range values are clipped and flagged; NaN or infinite ones raise ValueError.

    ## Observation Space
    ``Box(-inf, inf, (k,), float64)``, value / scale, the corners' entries corner by corner
    (named ``<corner>_<entry>``, :attr:`observation_names`), then the body's:

    ``observation="sensors"`` (default): per corner the body accelerometer over the corner
    (5 m/s^2), the hub accelerometer (50 m/s^2), the height sensor (0.05 m) and its rate over
    the step (0.5 m/s), the coil current (0.8 A); then the gyro's pitch rate (0.2 rad/s) and,
    on the full car, roll rate (``measured_pitch_rate``, ``measured_roll_rate``). Noise and
    offsets as the quarter car's sensors
    (:mod:`mr_suspension_env.sensors`), the gyro's :data:`GYRO_NOISE`, :data:`GYRO_OFFSET`;
    ``sensor_noise=False`` reads exactly.

    ``observation="kalman-body"``: the Kalman filter of the whole linear body on every sensor
    and the gyro (:mod:`mr_suspension_env.body_estimation`): per corner the quarter car's
    "kalman" entries (estimated deflection, body velocity over the corner, tyre deflection,
    wheel velocity; the two accelerometers' readings, the current), then the estimated heave
    velocity, pitch and roll rates, then the gyro's readings.
    ``observation="kalman"``: per corner a quarter car's Kalman filter on the corner's three
    sensors (the same entries), then the gyro's readings.
    ``observation="full"``: the state of the linear model (per corner the quarter car's "full"
    entries: deflection, body velocity over the corner, tyre deflection, wheel velocity, current;
    then heave velocity, pitch and roll rates).

    ``observation="privileged"``: per corner the deflection (0.05 m), the body's vertical
    velocity over the corner (0.5 m/s), the tyre deflection (0.01 m), the wheel velocity
    (1 m/s), the body's and the wheel's vertical accelerations (5, 50 m/s^2), the current
    (0.8 A): the quarter car's "privileged" entries; then heave velocity (0.5 m/s), pitch and
    roll rates (0.2 rad/s), heave (5 m/s^2), pitch and roll (5 rad/s^2) accelerations (no roll
    on the half car). True values, for reference controllers.

    ``render_mode="rgb_array"`` (or ``"human"``, the same in a window): a side view (heave and
    pitch over the left wheels) and on the full car a rear view (heave and roll), the motions
    three times larger, each damper's current as a bar
    (:func:`~mr_suspension_env.envs.render.draw_body`); ``render_fps`` is the control rate.

    With ``preview`` (True, a :class:`~mr_suspension_env.sensors.PreviewSpec` or a dict of its
    fields) the road-preview sensor's readings follow, corner by corner: the road elevation
    ahead of each wheel at the spec's times (``<corner>_road_ahead_<j>``, 0.05 m), with white
    noise (:class:`~mr_suspension_env.envs.preview.TrackPreview`).

    ## Rewards
    Named terms (``info["reward_terms"]``, weights by ``reward_weights``), each -weight x its
    mean over the step's samples (:data:`~mr_suspension_env.engine.body_period.TERMS`):
    ``comfort`` (the seat's Wk-weighted vertical acceleration squared, weight 1),
    ``pitch_comfort`` and ``roll_comfort`` (the We-weighted pitch and roll accelerations times
    ISO 2631-1's seat axis factors 0.40 and 0.63 m/rad, squared, weight 1: the three sum to
    the square of the vibration total value), ``rattle`` (the corners' mean of
    (deflection / 20 mm)^2, 0.3), ``road_holding`` (of (dynamic tyre load / 30 %)^2, 0.3),
    ``energy`` (coil power over its largest, 0).

    ## Starting State, Episode End
    At rest at static equilibrium, coils off, at the start of a new road (which starts level;
    the rear wheels on level road until they reach it). Truncation after ``episode_length``
    seconds, with ``info["episode_metrics"]`` (:meth:`BodyCarBatch.episode_metrics`).

    ## Arguments
    ``damper``, ``road`` (a name of :func:`mr_suspension_env.roads.make_road` given over
    distance: "iso8608" (default), "bump", "pothole", "profile", or "flat"; a SpatialRoad; a
    :class:`~mr_suspension_env.roads.tracks.TrackRoad`), ``road_class``, ``speed``,
    ``road_kwargs``, ``tracks`` (:data:`TRACKS`: "isotropic", the full car's default on an ISO
    road, "identical", "left", "right"), ``vehicle`` (a HalfCarParams or FullCarParams),
    ``episode_length``, ``control_period``, ``substeps``, ``reward_weights``, ``observation``,
    ``action_mode``, ``sensor_noise``, ``preview``. Unknown keywords raise TypeError.

    ## Info
    Every step, per corner (arrays over the corners): ``suspension_deflection`` [m], the body's
    (over the corner) and the wheel's ``body_acceleration``, ``wheel_acceleration`` [m/s^2],
    ``tyre_force`` [N],
    ``current``, ``command`` [A], ``damper_force`` [N], ``out_of_domain``, ``domain_excess``;
    and ``heave_acceleration`` [m/s^2], ``pitch_acceleration``, ``roll_acceleration``
    [rad/s^2], ``seat_acceleration`` [m/s^2], ``action_clipped``, ``time`` [s],
    ``reward_terms``.

    ## Version History
    * v0: initial release.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"],
                                          "render_fps": 100}  # fmt: skip
    kind: ClassVar[str] = "full"

    def _build(self, kwargs: dict[str, Any]) -> None:
        self.config = body_config_of(self.kind, kwargs)
        self.observation_space, self.action_space = body_spaces(self.config)
        self.action_shapes = (self.action_space.shape,)
        self.batch = BodyCarBatch(self.config, 1)
        self.observation_names = self.batch.observation_names
        self._shown = (np.zeros(self.config.corners), 0.0)  # the currents and time drawn

    def _outputs(self, row: FloatArray) -> tuple[float, dict[str, Any]]:
        info = self.batch.info(row)
        self._shown = (np.asarray(info["current"], dtype=float), float(info["time"]))
        return float(row[bp.BQ.reward]), info

    def reset(self, *args: Any, **kwargs: Any) -> tuple[FloatArray, dict[str, Any]]:
        self._shown = (np.zeros(self.config.corners), 0.0)  # before the reset's human frame
        return super().reset(*args, **kwargs)

    def _frame(self) -> np.ndarray:
        """The car as an RGB array (:func:`~mr_suspension_env.envs.render.draw_body`)."""
        currents, t = self._shown
        return rendering.draw_body(self.config, self.batch.x[0], currents, t)


class MRHalfCarEnv(MRBodyCarEnv):
    __doc__ = MRBodyCarEnv.__doc__
    kind = "half"


class MRFullCarEnv(MRBodyCarEnv):
    __doc__ = MRBodyCarEnv.__doc__
    kind = "full"


class MRBodyCarVectorEnv(MRQuarterCarVectorEnv):
    """``num_envs`` half or full cars with the arguments of :class:`MRBodyCarEnv`; results equal
    single environments seeded ``seed, seed + 1, ...``; the quarter car's vector environment
    (seeds, next-step autoreset, ``reset_cars``) over the body car's batch."""

    kind: ClassVar[str] = "full"

    def _build(self, kwargs: dict[str, Any]) -> None:
        self.config = body_config_of(self.kind, kwargs)
        self.single_observation_space, self.single_action_space = body_spaces(self.config)
        self.batch = BodyCarBatch(self.config, self.num_envs)
        self.observation_names = self.batch.observation_names

    def _outputs(self, out: FloatArray) -> tuple[FloatArray, dict[str, Any]]:
        return out[:, bp.BQ.reward].copy(), self.batch.info(out)


class MRHalfCarVectorEnv(MRBodyCarVectorEnv):
    __doc__ = MRBodyCarVectorEnv.__doc__
    kind = "half"


class MRFullCarVectorEnv(MRBodyCarVectorEnv):
    __doc__ = MRBodyCarVectorEnv.__doc__
    kind = "full"
