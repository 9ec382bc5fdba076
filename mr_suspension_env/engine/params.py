"""Pack an environment configuration into the one parameter vector the kernels read."""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.records import DAMPER, MAX_SECTIONS, P
from mr_suspension_env.dampers.forms import compiled_form
from mr_suspension_env.engine.observe import Q_SIZE, QUANTITIES
from mr_suspension_env.roads import kernel as road_kernel
from mr_suspension_env.sensors import pack as pack_sensors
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
    p = np.zeros(DAMPER + params.size)
    p[DAMPER:] = params
    return p, np.zeros(_damper_work(p, damper.state_size, scratch))


def pack(config, sos: np.ndarray, tables) -> tuple[np.ndarray, int]:
    """(parameter vector, work row size) of an EnvConfig with the Wk sections ``sos`` and the
    output ``tables`` (:class:`mr_suspension_env.envs.spec.OutputTables`)."""
    if sos.shape[0] > MAX_SECTIONS:  # pragma: no cover - Wk has 4 sections
        raise ValueError(f"the layout holds {MAX_SECTIONS} filter sections")
    damper_params, scratch = compiled_form(config.damper).pack(config.damper)
    obs = [len(tables.observation)]
    for name, scale in tables.observation:
        obs += [_index(name, "the observation mode"), scale]
    terms = [len(tables.terms)]
    for quantity, weight, reference, squared in tables.terms:
        terms += [_index(quantity, "a reward term"), weight, reference, squared]
    info = [len(tables.info), *(_index(name, "the info table") for name in tables.info)]
    tail = np.concatenate([damper_params, obs, terms, info])
    p = np.zeros(DAMPER + tail.size)
    p[DAMPER:] = tail
    car.pack(p, config.vehicle)
    p[P.period] = config.control_period
    p[P.substeps] = config.substeps
    p[P.h] = config.control_period / config.substeps
    p[P.physical] = config.action_mode == "physical"
    p[P.current_lo], p[P.current_hi] = config.damper.current_range
    road_kernel.pack(p, config.road)
    pack_sensors(p, config.sensors)
    p[P.sos_count] = sos.shape[0]
    p[P.sos : P.sos + sos.size] = sos.ravel()
    p[P.obs_table] = DAMPER + damper_params.size
    p[P.term_table] = p[P.obs_table] + len(obs)
    p[P.info_table] = p[P.term_table] + len(terms)
    p[P.work_quantities] = _damper_work(p, config.damper.state_size, scratch)
    p[P.work_terms] = p[P.work_quantities] + Q_SIZE
    return p, int(p[P.work_terms]) + len(tables.terms)
