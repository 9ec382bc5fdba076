"""Named columns of the arrays the compiled core works on, declared once.

Each layout is a named tuple of column offsets, so compiled code reads ``p[P.spring_stiffness]``
(numba freezes a global named tuple into constants) and Python code the same way.

* :data:`P`: the parameter vector of one environment configuration (filled by
  :func:`mr_suspension_env.engine.params.pack`). The damper model's own parameters start at
  :data:`DAMPER`; the observation, reward and info tables follow them at the offsets stored in
  ``P.obs_table``, ``P.term_table`` and ``P.info_table``.
* :data:`S`: one car's row of the state array: the integrated car state, the coil current, the
  time, the filter road's window, the running episode metrics and the sensors' offsets and
  last reading; the damper model's internal states follow at ``S_SIZE``.
* The work row of a car (scratch, no state kept between calls) is laid out by ``pack``: the
  damper's scratch from 0, then the damper's states, their four RK4 stage rates and a
  stage's states at ``P.work_rk4``, the quantities at
  ``P.work_quantities`` and the reward sums at ``P.work_terms``.
"""

from __future__ import annotations

from collections import namedtuple


def offsets(name: str, *fields: tuple[str, int]) -> tuple[tuple, int]:
    """A named tuple of the offsets of ``fields`` (name, size) laid end to end, and the size."""
    names, starts, at = [], [], 0
    for field, size in fields:
        names.append(field)
        starts.append(at)
        at += size
    return namedtuple(name, names)(*starts), at


#: Wk filter sections the metric row holds (the bilinear Wk has 4).
MAX_SECTIONS = 8

#: The running episode metrics of one car (:class:`mr_suspension_env.metrics.EpisodeMetrics`):
#: the running sums first, then the largest |deflection| [m], the counts of lift-offs, bump-stop
#: contacts and clipped actions, the airborne and in-bump-stop flags (to count entries), the
#: number of samples, and the Wk filter's two states per section.
M, METRIC_SIZE = offsets(
    "MetricRow",
    ("acc2", 1),  # sum of a_s^2 [m^2/s^4]
    ("aw2", 1),  # sum of a_w^2, the Wk-weighted a_s
    ("aw4", 1),  # sum of a_w^4
    ("d2", 1),  # sum of deflection^2 [m^2]
    ("tyre2", 1),  # sum of (tyre load - static load)^2 [N^2]
    ("power", 1),  # sum of coil power [W]
    ("outside", 1),  # samples outside the damper model's domain
    ("max_deflection", 1),
    ("lift_offs", 1),
    ("contacts", 1),
    ("clips", 1),
    ("airborne", 1),
    ("in_bump", 1),
    ("samples", 1),
    ("filter", 2 * MAX_SECTIONS),
)
#: The running sums of :data:`M`, in order.
SUMS = M._fields[: M.max_deflection]

#: Size of the road block in P, shared by every road's kernel form.
ROAD_SIZE = 12

P, DAMPER = offsets(
    "Params",
    # the vehicle (mr_suspension_env.vehicle.equations.pack)
    ("inv_sprung_mass", 1),  # 1/kg
    ("inv_unsprung_mass", 1),  # 1/kg
    ("spring_stiffness", 1),  # N/m
    ("tyre_stiffness", 1),  # N/m
    ("tyre_damping", 1),  # N s/m
    ("motion_ratio", 1),
    ("half_stroke", 1),  # m
    ("bump_stop_stiffness", 1),  # N/m
    ("static_load", 1),  # N
    ("coil_time_constant", 1),  # s
    ("coil_resistance", 1),  # Ohm
    ("damper_force_scale", 1),  # the installed damper's force over its model's
    # the control period
    ("period", 1),  # s
    ("substeps", 1),  # nominal RK4 steps per period
    ("h", 1),  # nominal RK4 step [s]
    # the action: mode (0 normalized, 1 physical) and the current range [A]
    ("physical", 1),
    ("current_lo", 1),
    ("current_hi", 1),
    # the road: its kernel form (mr_suspension_env.roads.kernel) and that form's parameters
    ("road_mode", 1),
    ("road", ROAD_SIZE),
    # ISO 2631-1 Wk filter sections of the running metrics (6 coefficients each)
    ("sos_count", 1),
    ("sos", 6 * MAX_SECTIONS),
    # the sensors: white-noise standard deviations of the body and wheel accelerometers
    # [m/s^2] and the height sensor [m] (mr_suspension_env.sensors)
    ("sensor_noise", 3),
    # the damper model's internal states
    ("damper_states", 1),
    # where the tables after the damper's parameters start (each its number of entries, then
    # the entries: OBS_ENTRY, TERM_ENTRY, one quantity index per info value)
    ("obs_table", 1),
    ("term_table", 1),
    ("info_table", 1),
    # the first column of the output row's observation, reward, reward terms and info values
    ("out_observation", 1),
    ("out_reward", 1),
    ("out_terms", 1),
    ("out_info", 1),
    # where the work row's parts start
    ("work_rk4", 1),
    ("work_quantities", 1),
    ("work_terms", 1),
)

#: An entry of the observation table: which quantity (its index in
#: :data:`mr_suspension_env.engine.observe.QUANTITIES`) and the scale it is divided by.
OBS_ENTRY, OBS_SIZE = offsets("ObservationEntry", ("quantity", 1), ("scale", 1))
#: An entry of the reward-term table: the quantity, the weight, the reference value it is
#: divided by and whether the ratio is squared (1) or not (0).
TERM_ENTRY, TERM_SIZE = offsets(
    "TermEntry", ("quantity", 1), ("weight", 1), ("reference", 1), ("squared", 1)
)

#: The filter road's window in the car's state row (from ``S.road``): the filter states of
#: two consecutive grid nodes and the level offset z(0) that makes the road start level.
WINDOW, WINDOW_SIZE = offsets(
    "FilterWindow", ("y0", 1), ("z0", 1), ("y1", 1), ("z1", 1), ("level", 1)
)

S, S_SIZE = offsets(
    "State",
    ("z_s", 1),
    ("v_s", 1),
    ("z_u", 1),
    ("v_u", 1),
    ("current", 1),  # actual coil current [A]
    ("time", 1),  # s
    ("road", WINDOW_SIZE),  # the filter road's window (WINDOW)
    ("metrics", METRIC_SIZE),  # the running metrics of mr_suspension_env.metrics
    ("sensor_bias", 3),  # this episode's sensor offsets, in the units of P.sensor_noise
    ("sensor_last", 1),  # the previous height-sensor reading [m], for its rate
)

#: Columns of the per-car key array: the filter road's key and window node, the sensors'
#: noise key and the number of readings taken.
K_ROAD, K_NODE, K_SENSOR, K_READINGS, K_SIZE = 0, 1, 2, 3, 4
