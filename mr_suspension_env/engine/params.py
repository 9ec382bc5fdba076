"""Pack an environment configuration into the one parameter vector the kernels read."""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.records import (
    DAMPER,
    MAX_SECTIONS,
    OBS_ENTRY,
    OBS_SIZE,
    TERM_ENTRY,
    TERM_SIZE,
    P,
)
from mr_suspension_env.dampers.base import parameter_vector
from mr_suspension_env.dampers.forms import compiled_form
from mr_suspension_env.engine import body_records as bp
from mr_suspension_env.engine.observe import Q_SIZE, QUANTITIES
from mr_suspension_env.metrics import SEAT_ROTATION_FACTORS, we_filter, wk_filter
from mr_suspension_env.roads import kernel as road_kernel
from mr_suspension_env.sensors import pack as pack_sensors
from mr_suspension_env.vehicle import body
from mr_suspension_env.vehicle import equations as car


def _index(name: str, table: str) -> int:
    if name not in QUANTITIES:
        raise ValueError(
            f"{table} names the quantity {name!r}, which the core does not compute; the "
            f"quantities are {list(QUANTITIES)} (mr_suspension_env.engine.observe)"
        )
    return list(QUANTITIES).index(name)


def _damper_work(p: np.ndarray, states: int, scratch: int) -> int:
    """Lay out the work row after the damper's ``scratch`` entries: its ``states``, their four
    RK4 stage rates and a stage's states; returns where that part ends."""
    p[P.damper_states] = states
    p[P.work_rk4] = scratch
    return scratch + 6 * states


def damper_vector(damper) -> tuple[np.ndarray, np.ndarray]:
    """The parameter vector holding only ``damper``'s part, and a work row for it (what the
    test rig's kernel reads)."""
    params, scratch = compiled_form(damper).pack(damper)
    p = parameter_vector(params)
    return p, np.zeros(_damper_work(p, damper.state_size, scratch))


def _table(record, size: int, entries: list[dict[str, float]]) -> list[float]:
    """A packed table: its number of entries, then each entry's values at the offsets of
    ``record`` (a record of :mod:`mr_suspension_env.base.records`, ``size`` values)."""
    packed: list[float] = [len(entries)]
    for values in entries:
        row = [0.0] * size
        for name, value in values.items():
            row[getattr(record, name)] = value
        packed += row
    return packed


def _pack_control(p: np.ndarray, config, sos: np.ndarray) -> None:
    """What every vehicle's vector holds alike: the control period and its RK4 steps, the
    action's mode and current range, the sensors' noise and the Wk sections ``sos`` of the
    running comfort metric."""
    p[P.period] = config.control_period
    p[P.substeps] = config.substeps
    p[P.h] = config.control_period / config.substeps
    p[P.physical] = config.action_mode == "physical"
    p[P.current_lo], p[P.current_hi] = config.damper.current_range
    pack_sensors(p, config.sensors)
    p[P.sos_count] = sos.shape[0]
    p[P.sos : P.sos + sos.size] = sos.ravel()


def pack(config, sos: np.ndarray, layout) -> tuple[np.ndarray, int]:
    """(parameter vector, work row size) of an EnvConfig with the Wk sections ``sos`` and the
    output row ``layout`` (:class:`mr_suspension_env.engine.outputs.OutputLayout`)."""
    if sos.shape[0] > MAX_SECTIONS:  # pragma: no cover - Wk has 4 sections
        raise ValueError(f"the layout holds {MAX_SECTIONS} filter sections")
    tables = layout.tables
    damper_params, scratch = compiled_form(config.damper).pack(config.damper)
    obs = _table(OBS_ENTRY, OBS_SIZE, [
        {"quantity": _index(name, "the observation mode"), "scale": scale}
        for name, scale in tables.observation
    ])  # fmt: skip
    terms = _table(TERM_ENTRY, TERM_SIZE, [
        {"quantity": _index(quantity, "a reward term"), "weight": weight,
         "reference": reference, "squared": squared}
        for quantity, weight, reference, squared in tables.terms
    ])  # fmt: skip
    info = [len(tables.info), *(_index(name, "the info table") for name in tables.info)]
    tail = np.concatenate([damper_params, obs, terms, info])
    p = np.zeros(DAMPER + tail.size)
    p[DAMPER:] = tail
    car.pack(p, config.vehicle)
    _pack_control(p, config, sos)
    road_kernel.pack(p, config.road)
    p[P.obs_table] = DAMPER + damper_params.size
    p[P.term_table] = p[P.obs_table] + len(obs)
    p[P.info_table] = p[P.term_table] + len(terms)
    p[P.out_observation] = layout.observation.start
    p[P.out_reward] = layout.reward
    p[P.out_terms] = layout.terms.start
    p[P.out_info] = layout.info.start
    p[P.work_quantities] = _damper_work(p, config.damper.state_size, scratch)
    p[P.work_terms] = p[P.work_quantities] + Q_SIZE
    return p, int(p[P.work_terms]) + len(tables.terms)


def pack_body(config) -> tuple[np.ndarray, np.ndarray, int]:
    """(p, b, work row size) of a half or full car's configuration
    (:class:`~mr_suspension_env.envs.body_spec.BodyCarConfig`): ``p`` the quarter car's vector
    with the damper, the period, the action, the Wk sections and the sensors' noise (its
    vehicle and table fields unused), ``b`` the vehicle block and the ride block
    (:mod:`mr_suspension_env.engine.body_records`)."""
    damper_params, scratch = compiled_form(config.damper).pack(config.damper)
    p = np.zeros(DAMPER + damper_params.size)
    p[DAMPER:] = damper_params
    axles = config.axles
    p[P.coil_time_constant] = axles.coil_time_constant
    p[P.coil_resistance] = axles.coil_resistance
    p[P.damper_force_scale] = 1.0
    rate = config.substeps / config.control_period
    we = we_filter(rate)
    _pack_control(p, config, wk_filter(rate))
    width = _damper_work(p, config.damper.state_size, scratch)
    ride = bp.R0
    b = np.zeros(ride + bp.RIDE_SIZE)
    b[:ride] = body.pack(config.vehicle)
    b[ride + bp.RIDE.speed], b[ride + bp.RIDE.dx] = config.road.speed, config.road.dx
    b[ride + bp.RIDE.we_count] = we.shape[0]
    b[ride + bp.RIDE.we_sos : ride + bp.RIDE.we_sos + we.size] = we.ravel()
    b[ride + bp.RIDE.pitch_factor] = SEAT_ROTATION_FACTORS["pitch"]
    b[ride + bp.RIDE.roll_factor] = SEAT_ROTATION_FACTORS["roll"]
    for j, name in enumerate(bp.TERMS):
        b[ride + bp.RIDE.weights + j] = config.reward_weights[name]
    b[ride + bp.RIDE.rattle_reference] = bp.REFERENCES["rattle"]
    b[ride + bp.RIDE.road_holding_reference] = bp.REFERENCES["road_holding"]
    b[ride + bp.RIDE.energy_reference] = axles.coil_resistance * config.damper.current_range[1] ** 2
    b[ride + bp.RIDE.gyro_noise] = config.gyro_noise
    return p, b, max(width, bp.BW_SIZE)
