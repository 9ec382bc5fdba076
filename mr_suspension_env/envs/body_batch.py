"""N half or full cars of one configuration, stepped together by the compiled core (as
:mod:`.batch` is the quarter car's): the state, each car's road grid, the output rows, the
per-corner Kalman filters of the "kalman" mode."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.random import Generator

from mr_suspension_env.base.jit import compile_announced
from mr_suspension_env.body_estimation import body_estimator, body_kalman_observation, body_readings
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.engine import body_records as bp
from mr_suspension_env.engine.kernels import kernels, step_kernel
from mr_suspension_env.engine.outputs import PREVIEW_SCALE
from mr_suspension_env.engine.params import pack_body
from mr_suspension_env.engine.period import BOUNDS
from mr_suspension_env.envs.body_spec import (
    BODY_INFO,
    CORNER_INFO,
    ESTIMATED,
    FLAGS,
    SENSOR_ENTRIES,
    BodyCarConfig,
    body_rates,
    corner_config,
    mode_entries,
    observation_names,
)
from mr_suspension_env.envs.preview import TrackPreview
from mr_suspension_env.estimation import kalman_observation, quarter_car_estimator, readings
from mr_suspension_env.metrics import SEAT_ROTATION_FACTORS, comfort_label
from mr_suspension_env.vehicle.body import X_SIZE


class BodyCarBatch:
    """N half or full cars of one configuration, stepped together by the compiled core: the
    state (:data:`~mr_suspension_env.engine.body_records.BS`), each car's road grid, the output
    rows (:data:`~mr_suspension_env.engine.body_records.BQ`)."""

    def __init__(self, config: BodyCarConfig, n_cars: int) -> None:
        self.config, self.n = config, int(n_cars)
        self.p, self.b, width = pack_body(config)
        corners, states = config.corners, config.damper.state_size
        self.state = np.zeros((self.n, bp.BS_SIZE + corners * states))
        self.keys = np.zeros((self.n, bp.BK_SIZE), dtype=np.uint64)
        reach = config.ride_length + config.preview_reach
        self.grid = np.zeros((self.n, 2, 2, config.road.nodes(reach)))
        self.out = np.zeros((self.n, bp.BQ_SIZE))
        self.work = np.zeros((self.n, 1 + corners, width))
        self.observation_names = tuple(name for name, _, _ in observation_names(config))
        core = mode_entries(config, ESTIMATED.get(config.observation, config.observation))
        self._columns = np.array([column for _, column, _ in core])
        self._scales = np.array([scale for _, _, scale in core])
        #: the scales of the body's estimated rates ("kalman-body")
        self._rate_scales = np.array([scale for _, _, scale in body_rates(config)])
        #: the per-corner Kalman filters of the "kalman" mode (else empty), the body's of
        #: "kalman-body" (else None)
        self.estimators, self.estimator = [], None
        if config.observation == "kalman":
            self.estimators = [quarter_car_estimator(corner_config(config, c), self.n)
                               for c in range(config.corners)]  # fmt: skip
        elif config.observation == "kalman-body":
            self.estimator = body_estimator(config, self.n)
        #: the road-preview sensor (None without one)
        self.preview = None if config.preview is None else TrackPreview(config, self.n)
        self._fixed_grid = None if config.road.is_random else self._road_grid()
        self.kernels = kernels(form_name(config.damper))
        self.step_kernel = step_kernel(self.kernels, self.n, body=True)
        self._announce = True

    def _road_grid(self) -> FloatArray:
        config = self.config
        return config.road.grid(config.ride_length, config.track_width, config.preview_reach)

    def reset(self, index: int | Sequence[int], rng: Generator | Sequence[Generator]) -> None:
        """Cars ``index`` at rest at static equilibrium, coils off, t = 0, each on a new road
        and new sensor offsets drawn from its own generator (road first)."""
        cars = np.atleast_1d(np.asarray(index, dtype=np.int64))
        rngs = [rng] if isinstance(rng, Generator) else list(rng)
        if len(rngs) != cars.size:
            raise ValueError(f"need one generator per car; got {len(rngs)} for {cars.size}")
        config = self.config
        self.state[cars] = 0.0
        self.state[cars, bp.BS_SIZE :] = np.tile(config.damper.initial_state(), config.corners)
        bias = bp.BS.sensor_bias
        for car, generator in zip(cars, rngs, strict=True):
            if self._fixed_grid is None:
                config.road.reset(generator)
                self.grid[car] = self._road_grid()
            else:
                self.grid[car] = self._fixed_grid
            key = int(generator.integers(0, 2**63, dtype=np.int64))
            offsets = config.sensors.offset * generator.standard_normal(
                (config.corners, bp.SENSOR_SIZE)
            )
            gyro = config.gyro_offset * generator.standard_normal(bp.GYRO_SIZE)
            self.keys[car] = key, 0
            for per_car in (*self.estimators, self.estimator, self.preview):
                if per_car is not None:
                    per_car.reset(car)
            self.state[car, bias : bias + bp.SENSOR_SIZE * config.corners] = offsets.ravel()
            self.state[car, bp.BS.gyro_bias : bp.BS.gyro_bias + bp.GYRO_SIZE] = gyro

    def observation_at_rest(self, index: int | Sequence[int]) -> FloatArray:
        """Observations of cars ``index`` at their present state (after a reset: at rest), one
        row per car, or one observation for an integer ``index``."""
        cars = np.atleast_1d(np.asarray(index, dtype=np.int64))
        compile_announced(self.kernels.body_look, self.p, self.b, self.state, self.keys,
                          self.grid, self.out, self.work, cars)  # fmt: skip
        observations = self.observations(cars)
        return observations[0] if np.ndim(index) == 0 else observations

    def observations(self, cars: np.ndarray | slice = slice(None)) -> FloatArray:
        """The observations of ``cars`` at their present state; with the road-preview sensor,
        its readings after them (read now: call once per step)."""
        observed = self._mode_observations(cars)
        if self.preview is None:
            return observed
        times = self.state[cars, bp.BS.time]
        ahead = self.preview.read(self.grid, times, self.keys[cars, bp.BK_SENSOR], cars)
        return np.hstack([observed, ahead / PREVIEW_SCALE])

    def _mode_observations(self, cars: np.ndarray | slice) -> FloatArray:
        core = self.out[cars][:, self._columns] / self._scales
        if self.config.observation not in ESTIMATED:
            return core
        corners, gyro = self._split(core)
        if self.estimator is not None:  # the body's filter
            x = self.estimator.x[cars]
            parts = body_kalman_observation(self.estimator.force, x, corners)
            rates = x[:, self.estimator.force.at.rates] / self._rate_scales
            return np.hstack([*parts, rates, gyro])
        parts = [kalman_observation(estimator.x[cars], sensors)
                 for estimator, sensors in zip(self.estimators, corners, strict=True)]  # fmt: skip
        return np.hstack([*parts, gyro])

    def _split(self, core: FloatArray) -> tuple[list[FloatArray], FloatArray]:
        """A "sensors" observation (the core's, of an estimated mode) as each corner's, in the
        quarter car's layout, and the gyro's readings after them (scaled)."""
        width, corners = SENSOR_ENTRIES, self.config.corners
        parts = [core[:, c * width : (c + 1) * width] for c in range(corners)]
        return parts, core[:, corners * width :]

    def step(self, actions: FloatArray) -> FloatArray:
        """Advance every car by one control period; ``actions`` (N, corners) in the action
        mode (clipped and counted if outside; non-finite ones raise ValueError before anything
        moves). Returns the output rows (the batch's own array)."""
        actions = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.n, -1)
        args = (self.p, self.b, self.state, self.keys, self.grid, actions, self.out, self.work)
        kernel = self.step_kernel
        if self._announce:
            self._announce = False
            status = compile_announced(kernel, *args)
        else:
            status = kernel(*args)
        if status:
            self._fail(status, actions)
        if self.config.observation in ESTIMATED:
            corners, gyro = self._split(self.out[:, self._columns] / self._scales)
            if self.estimator is not None:
                gyro_scales = self._scales[self.config.corners * SENSOR_ENTRIES :]
                self.estimator.update(*body_readings(corners, gyro * gyro_scales))
            else:
                for estimator, sensors in zip(self.estimators, corners, strict=True):
                    estimator.update(*readings(sensors))
        return self.out

    def _fail(self, status: int, actions: FloatArray) -> None:
        if status < 0:
            raise ValueError(f"actions must be finite; got {actions[~np.isfinite(actions)][:5]}")
        time = self.state[:, bp.BS.time].max()
        road_end = (self.grid.shape[3] - 2) * self.config.road.dx / self.config.road.speed
        if time > road_end:
            raise RuntimeError(
                f"the ride outran its road ({road_end:.2f} s of grid): step no further than "
                "episode_length without a reset"
            )
        raise FloatingPointError(
            f"the state of {status} car(s) became non-finite or left the physical bounds "
            f"(|z| < {BOUNDS[0]:g} m, |v| < {BOUNDS[1]:g} m/s, |a| < {BOUNDS[2]:g} m/s^2) by "
            f"t = {time:.4f} s: the integration failed for this damper and road (a smaller "
            "control_period or more substeps may help)"
        )

    def info(self, rows: FloatArray) -> dict[str, Any]:
        """The step's info from output rows: of one car (``rows`` (BQ_SIZE,)) per-corner
        values as (corners,) arrays and the body's as floats; of k cars ((k, BQ_SIZE)) as
        (k, corners) and (k,) arrays."""
        corners = self.config.corners
        rows = rows.copy()  # the info's arrays are views of this copy
        single = rows.ndim == 1
        scalars = rows.tolist() if single else None
        info: dict[str, Any] = {}
        for name in CORNER_INFO:
            at = getattr(bp.BQ, name)
            values = rows[..., at : at + corners]
            info[name] = values != 0.0 if name in FLAGS else values
        for name in BODY_INFO:
            at = getattr(bp.BQ, name)
            value = scalars[at] if single else rows[:, at]
            info[name] = value != 0.0 if name in FLAGS else value
        terms = scalars[bp.BQ.terms :] if single else rows[:, bp.BQ.terms :].T
        info["reward_terms"] = dict(zip(bp.TERMS, terms, strict=True))
        return info

    def episode_metrics(self, car: int) -> dict[str, Any]:
        """Car ``car``'s episode metrics so far: ISO 2631-1 at the seat (Wk-weighted vertical
        RMS ``weighted_rms`` and VDV; We-weighted pitch and roll RMS [rad/s^2]; the vibration
        total value ``vibration_total_value`` = sqrt(a_wz^2 + (0.40 a_w,pitch)^2 +
        (0.63 a_w,roll)^2) [m/s^2] and its comfort label), the RMS over the corners of the
        deflection and of the dynamic tyre load (and each corner's in ``*_corners``), the
        largest deflection, lift-offs and bump-stop contacts of all corners, the coils' mean
        power together, the share of corner samples outside the damper's domain, the clips."""
        row = self.state[car, bp.BS.metrics : bp.BS.metrics + bp.BM_SIZE]
        samples = max(row[bp.BM.samples], 1.0)
        corners = self.config.corners
        h = self.config.control_period / self.config.substeps

        def per_corner(field: str) -> FloatArray:
            return row[getattr(bp.BM, field) : getattr(bp.BM, field) + corners]

        aw = math.sqrt(row[bp.BM.seat_aw2] / samples)
        pitch = math.sqrt(row[bp.BM.pitch_we2] / samples)
        roll = math.sqrt(row[bp.BM.roll_we2] / samples)
        total = math.sqrt(aw**2 + (SEAT_ROTATION_FACTORS["pitch"] * pitch) ** 2
                          + (SEAT_ROTATION_FACTORS["roll"] * roll) ** 2)  # fmt: skip
        d2, tyre2 = per_corner("d2") / samples, per_corner("tyre2") / samples
        return {
            "duration": float(row[bp.BM.samples] * h),
            "weighted_rms": aw,
            "vdv": float((row[bp.BM.seat_aw4] * h) ** 0.25),
            "body_acceleration_rms": math.sqrt(row[bp.BM.seat_acc2] / samples),
            "pitch_weighted_rms": pitch,
            "roll_weighted_rms": roll,
            "vibration_total_value": total,
            "comfort": comfort_label(total),
            "deflection_rms": math.sqrt(d2.mean()),
            "deflection_rms_corners": np.sqrt(d2),
            "deflection_max": float(per_corner("max_deflection").max()),
            "dynamic_tyre_load_rms": math.sqrt(tyre2.mean()),
            "dynamic_tyre_load_rms_corners": np.sqrt(tyre2),
            "tyre_lift_offs": int(per_corner("lift_offs").sum()),
            "bump_stop_contacts": int(per_corner("contacts").sum()),
            "coil_power_mean": row[bp.BM.power] / samples,
            "out_of_domain_share": row[bp.BM.outside] / (samples * corners),
            "action_clips": int(row[bp.BM.clips]),
        }

    @property
    def x(self) -> FloatArray:
        """Each car's state (N, 14): the body's heave [m], pitch and roll [rad], the wheels'
        heights [m], then their rates (:data:`~mr_suspension_env.vehicle.body.X`)."""
        return self.state[:, bp.BS.x : bp.BS.x + X_SIZE]
