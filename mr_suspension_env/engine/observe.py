"""The named quantities of one evaluation of the car, from which the observation, the reward
terms and the info values are drawn.

:data:`QUANTITIES` names them in the order :func:`quantities` writes them. The tables of
:mod:`mr_suspension_env.engine.outputs` (observation modes, reward terms, info keys) refer to
these names; :func:`mr_suspension_env.engine.params.pack` turns the tables into index arrays,
and the kernels gather from the quantities. A new observation entry, reward term or info key
made of these quantities is an edit of a table only; a new quantity is a name here and one
line in :func:`quantities`.
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import called
from mr_suspension_env.base.random import normal_pair
from mr_suspension_env.base.records import K_READINGS, K_SENSOR, P, S, offsets
from mr_suspension_env.metrics import wk_output

#: name -> unit
QUANTITIES: dict[str, str] = {
    "body_acceleration": "m/s^2",
    "wheel_acceleration": "m/s^2",
    "suspension_deflection": "m",  # z_s - z_u
    "suspension_velocity": "m/s",
    "body_velocity": "m/s",
    "tyre_deflection": "m",  # z_u - z_r
    "wheel_velocity": "m/s",
    "current": "A",  # actual coil current
    "command": "A",  # commanded coil current
    "tyre_force": "N",  # tyre normal load, never negative
    "dynamic_tyre_load": "1",  # (tyre load - static load) / static load
    "damper_force": "N",  # on the damper axis, > 0 resists extension
    "bump_stop_force": "N",  # on the damper axis
    "coil_power": "W",  # R i^2
    "out_of_domain": "1",  # 1 outside the damper model's trusted domain
    "domain_excess": "1",  # distance from the damper model's fitted domain
    "action_clipped": "1",  # 1 if the action was outside the action space
    "time": "s",
    # ISO 2631-1 Wk-weighted body acceleration: the output of the episode metrics' running Wk
    # filter at this instant (the comfort reward's quantity; 0 at rest)
    "weighted_body_acceleration": "m/s^2",
    # what the sensors read at the end of a control period (mr_suspension_env.sensors); only
    # there: use them for observations, not for reward terms sampled inside the period
    "measured_body_acceleration": "m/s^2",
    "measured_wheel_acceleration": "m/s^2",
    "measured_deflection": "m",
    "measured_deflection_rate": "m/s",  # the height sensor's difference over the period
}
Q, Q_SIZE = offsets("Quantities", *((name, 1) for name in QUANTITIES))


@called
def quantities(row, q, p, state, n, z_s, v_s, z_u, v_u, forces, road_z, current, command,
               clipped, time):  # fmt: skip
    """Write every quantity of car n into row[q:] from its state (the car's ``z_s, v_s, z_u,
    v_u`` and, in ``state``, its metrics' Wk filter), the evaluation's ``forces`` (a_s, a_u,
    damper force, bump stop, tyre load, outside, excess), the road elevation, the coil current
    and command [A], the clip flag and the time [s]."""
    body, wheel, damper, bump, load, outside, excess = forces
    static = p[P.static_load]
    row[q + Q.body_acceleration] = body
    row[q + Q.wheel_acceleration] = wheel
    row[q + Q.suspension_deflection] = z_s - z_u
    row[q + Q.suspension_velocity] = v_s - v_u
    row[q + Q.body_velocity] = v_s
    row[q + Q.tyre_deflection] = z_u - road_z
    row[q + Q.wheel_velocity] = v_u
    row[q + Q.current] = current
    row[q + Q.command] = command
    row[q + Q.tyre_force] = load
    row[q + Q.dynamic_tyre_load] = (load - static) / static
    row[q + Q.damper_force] = damper
    row[q + Q.bump_stop_force] = bump
    row[q + Q.coil_power] = p[P.coil_resistance] * current * current
    row[q + Q.out_of_domain] = 1.0 if outside else 0.0
    row[q + Q.domain_excess] = excess
    row[q + Q.action_clipped] = 1.0 if clipped else 0.0
    row[q + Q.time] = time
    row[q + Q.weighted_body_acceleration] = wk_output(
        p, P.sos, int(p[P.sos_count]), state, n, S.metrics, body
    )


@called
def measure(row, q, p, state, keys, n, first):
    """The sensors' readings of car n from the quantities at row[q:]: the true value, the
    episode's offset and white noise (two normal pairs of the car's sensor stream per
    reading). ``first`` (the reading at a reset) has no previous height reading: rate 0."""
    j = keys[n, K_READINGS]
    w1, w2 = normal_pair(keys[n, K_SENSOR], np.uint64(2) * j)
    w3, _ = normal_pair(keys[n, K_SENSOR], np.uint64(2) * j + np.uint64(1))
    keys[n, K_READINGS] = j + np.uint64(1)
    noise, bias = P.sensor_noise, S.sensor_bias
    row[q + Q.measured_body_acceleration] = (
        row[q + Q.body_acceleration] + state[n, bias] + p[noise] * w1
    )
    row[q + Q.measured_wheel_acceleration] = (
        row[q + Q.wheel_acceleration] + state[n, bias + 1] + p[noise + 1] * w2
    )
    height = row[q + Q.suspension_deflection] + state[n, bias + 2] + p[noise + 2] * w3
    row[q + Q.measured_deflection] = height
    rate = 0.0 if first else (height - state[n, S.sensor_last]) / p[P.period]
    row[q + Q.measured_deflection_rate] = rate
    state[n, S.sensor_last] = height
