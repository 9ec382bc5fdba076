"""One control period of a half or a full car: its named steps (its records are
:mod:`.body_records`).

The period of :mod:`.period`, for a body on two or four corners
(:mod:`mr_suspension_env.vehicle.body`): every coil holds its command while its current
follows with the first-order lag (:func:`~.period.coil_current`, integrated exactly); the car
(14 states) and each corner's damper states advance by ``substeps`` classical Runge-Kutta
steps with each wheel's road (:func:`~mr_suspension_env.roads.tracks.track_at`) and each
coil's current at every stage; a nominal step whose damper states are stiff (LuGre, at any
corner) is split as the quarter car's is (:data:`~.period.STIFF_STEP`). At the start of each
nominal step the running episode metrics and the reward terms take a sample; at the period's
end the car is evaluated once more for the quantities (:data:`BQ`), which the environment
gathers its observation and info from.

The composition of these steps is ``body_period`` in
:mod:`mr_suspension_env.engine.kernel_template`, compiled beside the quarter car's once per
damper form. Each corner's damper has a work row of its own (``work[n, 1 + c]``, the layout
the quarter car's packing gives one damper: its scratch, its states and their stage rates),
so the damper forms run unchanged; ``work[n, 0]`` is the car's (:data:`BW`).
"""

from __future__ import annotations

import math

import numpy as np

from mr_suspension_env.base.jit import called, jit
from mr_suspension_env.base.random import normal_pair
from mr_suspension_env.base.records import P
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.body_records import (
    BK_READINGS,
    BK_SENSOR,
    BM,
    BQ,
    BS,
    BS_SIZE,
    BW,
    C4,
    GYRO,
    R0,
    READING_PAIRS,
    RIDE,
    SENSOR,
    SENSOR_SIZE,
    TERMS,
)
from mr_suspension_env.engine.period import BOUNDS, STIFF_STEP, coil_current, command
from mr_suspension_env.metrics import sos_peek, sos_step
from mr_suspension_env.roads.tracks import track_at
from mr_suspension_env.vehicle import body
from mr_suspension_env.vehicle.body import (
    BODY,
    BODY_DOF,
    CORNER,
    LOAD,
    LOAD_SIZE,
    ROAD,
    ROAD_SIZE,
    X_SIZE,
    Q,
    X,
)


@jit
def corners(b):
    return int(b[BODY.corners])


@jit
def wheel_road(b, grid, n, c, t):
    """Corner c's road on car n's grid at time t [s]: (elevation [m], velocity [m/s]) of its
    track, its wheel behind the front axle by its distance."""
    k = body.corner(c)
    return track_at(grid, n, int(b[k + CORNER.track]), b[R0 + RIDE.dx], b[R0 + RIDE.speed],
                    b[k + CORNER.behind], t)  # fmt: skip


@called
def stage_inputs(p, b, state, grid, work, n, offset, t):
    """Each coil's current at ``offset`` [s] into the period that began at t [s] and each
    wheel's road there, to the car's work row (:func:`prepare_all` then prepares the dampers
    for the currents); returns the stage's time."""
    w = work[n, 0]
    for c in range(corners(b)):
        w[BW.current + c] = coil_current(p, w[BW.command + c], w[BW.i0 + c], offset)
        z, v = wheel_road(b, grid, n, c, t + offset)
        w[BW.road + c * ROAD_SIZE + ROAD.elevation] = z
        w[BW.road + c * ROAD_SIZE + ROAD.velocity] = v
    return t + offset


@jit(inline="always")  # takes the damper's functions: see base.jit
def prepare_all(prepare, p, b, work, n):
    """Each corner's damper prepared for its coil's current in the car's work row."""
    w = work[n, 0]
    for c in range(corners(b)):
        prepare(p, work[n, 1 + c], w[BW.current + c])


@jit(inline="always")  # takes the damper's functions: see base.jit
def evaluate(force, p, b, work, n, x, xo, z, rate, k):
    """The car at the state x[xo:] with each damper's states at row[z:] of its own row, their
    rates to row[rate:]: the accelerations to the work row's ``acc``, each corner's damper
    force, loads and domain values; the state's rates to stage ``k``'s slot of ``BW.k``."""
    w = work[n, 0]
    scale = p[P.damper_force_scale]
    for c in range(corners(b)):
        d, v = body.damper_motion(b, c, x, xo)
        f, outside, excess = force(p, work[n, 1 + c], d, v, z, rate)
        w[BW.force + c] = scale * f
        w[BW.outside + c] = 1.0 if outside else 0.0
        w[BW.excess + c] = excess
    body.accelerations(b, x, xo, w, BW.force, w, BW.road, w, BW.acc, w, BW.loads)
    at = BW.k + k * X_SIZE
    for j in range(body.COORDINATES):
        w[at + j] = x[xo + X.dq + j]
        w[at + body.COORDINATES + j] = w[BW.acc + j]


@called
def along(w, c, k):
    """The stage state xs = x0 + c (the rates at stage k) in the work row w."""
    at = BW.k + k * X_SIZE
    for j in range(X_SIZE):
        w[BW.xs + j] = w[BW.x0 + j] + c * w[at + j]


@called
def combine(w, h):
    """x0 advanced by the RK4 step h from the four stages' rates."""
    for j in range(X_SIZE):
        w[BW.x0 + j] = rk4.combine(w[BW.x0 + j], h, w[BW.k + j], w[BW.k + X_SIZE + j],
                                   w[BW.k + 2 * X_SIZE + j], w[BW.k + 3 * X_SIZE + j])  # fmt: skip


@called
def dampers_along(p, b, work, n, c, rate_in):
    """Each corner's damper states staged along their rates at ``rate_in``."""
    k, z, _, _, _, _, zt = rk4.offsets(p)
    for j in range(corners(b)):
        rk4.along(work[n, 1 + j], zt, z, c, rate_in, k)


@called
def dampers_advance(p, b, work, n, h):
    for c in range(corners(b)):
        rk4.advance(p, work[n, 1 + c], h)


@jit(inline="always")  # takes the damper's functions: see base.jit
def refined(stiffness, p, b, work, n):
    """RK4 steps per nominal step at the state x0 (each damper prepared): keeps the stiffest
    corner's stiffness x step <= STIFF_STEP."""
    w = work[n, 0]
    most = 0.0
    for c in range(corners(b)):
        d, v = body.damper_motion(b, c, w, BW.x0)
        most = max(most, stiffness(p, work[n, 1 + c], d, v))
    return max(1, math.ceil(most * p[P.h] / STIFF_STEP))


@jit(inline="always")  # takes the compositions of the kernels' module: see base.jit
def rk4_step(evaluate_car, prepare_car, p, b, state, grid, work, n, s, r, m, t):
    """RK4 step r of nominal step s (split into m) from x0, whose evaluation (stage 0) is in
    the work row; leaves the step's end in x0 and its inputs (current, road) in the row.
    ``evaluate_car`` and ``prepare_car`` are :func:`evaluate` and :func:`prepare_all` with
    the damper form's functions, compiled once each in the kernels' module (inlined at every
    stage, they multiplied the compile time)."""
    _, _z, r1, r2, r3, r4, zt = rk4.offsets(p)
    w = work[n, 0]
    h = p[P.h] / m
    stage_inputs(p, b, state, grid, work, n, rk4.stage_offset(p, s, r, m, rk4.MIDDLE), t)
    prepare_car(p, b, work, n)
    # the stages as int64 variables, not literals: numba would compile a callee per literal
    first, second, third, fourth = np.int64(0), np.int64(1), np.int64(2), np.int64(3)
    along(w, 0.5 * h, first)
    dampers_along(p, b, work, n, 0.5 * h, r1)
    evaluate_car(p, b, work, n, w, BW.xs, zt, r2, second)
    along(w, 0.5 * h, second)
    dampers_along(p, b, work, n, 0.5 * h, r2)
    evaluate_car(p, b, work, n, w, BW.xs, zt, r3, third)
    stage_inputs(p, b, state, grid, work, n, rk4.stage_offset(p, s, r, m, rk4.END), t)
    prepare_car(p, b, work, n)
    along(w, h, third)
    dampers_along(p, b, work, n, h, r3)
    evaluate_car(p, b, work, n, w, BW.xs, zt, r4, fourth)
    combine(w, h)
    dampers_advance(p, b, work, n, h)


@jit
def seat_acceleration(b, w):
    """The seat's vertical acceleration [m/s^2] from the body's accelerations in the work row."""
    return body.lever_sum(b, BODY.seat, w, BW.acc)


@called
def sample(p, b, state, work, n):
    """The nominal step's sample at x0 (evaluated): the running episode metrics and the
    reward terms' sums."""
    w = work[n, 0]
    m = BS.metrics
    seat = seat_acceleration(b, w)
    state[n, m + BM.seat_acc2] += seat * seat
    aw = sos_step(p, P.sos, int(p[P.sos_count]), state, n, m + BM.wk, seat)
    we = int(b[R0 + RIDE.we_count])
    pitch = sos_step(b, R0 + RIDE.we_sos, we, state, n, m + BM.we_pitch, w[BW.acc + Q.pitch])
    roll = sos_step(b, R0 + RIDE.we_sos, we, state, n, m + BM.we_roll, w[BW.acc + Q.roll])
    state[n, m + BM.seat_aw2] += aw * aw
    state[n, m + BM.seat_aw4] += aw * aw * aw * aw
    state[n, m + BM.pitch_we2] += pitch * pitch
    state[n, m + BM.roll_we2] += roll * roll
    count = corners(b)
    rattle = holding = power = 0.0
    for c in range(count):
        k = body.corner(c)
        d, _ = body.deflection(b, c, w, BW.x0)
        load = w[BW.loads + c * LOAD_SIZE + LOAD.tyre]
        dyn = (load - b[k + CORNER.static_load]) / b[k + CORNER.static_load]
        i = w[BW.current + c]
        watts = p[P.coil_resistance] * i * i
        state[n, m + BM.d2 + c] += d * d
        state[n, m + BM.tyre2 + c] += dyn * dyn
        state[n, m + BM.max_deflection + c] = max(state[n, m + BM.max_deflection + c], abs(d))
        state[n, m + BM.power] += watts
        state[n, m + BM.outside] += w[BW.outside + c]
        lifted = load <= 0.0
        if lifted and state[n, m + BM.airborne + c] == 0.0:
            state[n, m + BM.lift_offs + c] += 1.0
        state[n, m + BM.airborne + c] = 1.0 if lifted else 0.0
        bump = w[BW.loads + c * LOAD_SIZE + LOAD.bump_stop] != 0.0
        if bump and state[n, m + BM.in_bump + c] == 0.0:
            state[n, m + BM.contacts + c] += 1.0
        state[n, m + BM.in_bump + c] = 1.0 if bump else 0.0
        rattle += (d / b[R0 + RIDE.rattle_reference]) ** 2
        holding += (dyn / b[R0 + RIDE.road_holding_reference]) ** 2
        power += watts
    state[n, m + BM.samples] += 1.0
    pitch_m = b[R0 + RIDE.pitch_factor] * pitch
    roll_m = b[R0 + RIDE.roll_factor] * roll
    values = (aw * aw, pitch_m * pitch_m, roll_m * roll_m, rattle / count, holding / count,
              power / (count * b[R0 + RIDE.energy_reference]))  # fmt: skip
    for j in range(len(TERMS)):
        w[BW.terms + j] += values[j]


@called
def quantities(p, b, state, keys, work, out, n):
    """Car n's quantities (:data:`BQ`) at the state x0 (evaluated) to its output row, the
    sensors' readings with them (the first reading of an episode, at its reset, has no
    previous height reading: its rate is 0)."""
    w, o = work[n, 0], out[n]
    m = BS.metrics
    j = keys[n, BK_READINGS]
    first = j == 0
    keys[n, BK_READINGS] = j + np.uint64(1)
    noise, bias, gyro = P.sensor_noise, BS.sensor_bias, b[R0 + RIDE.gyro_noise]
    count = corners(b)
    for c in range(C4):
        for col in (BQ.suspension_deflection, BQ.suspension_velocity, BQ.tyre_deflection,
                    BQ.wheel_velocity,
                    BQ.wheel_acceleration, BQ.body_velocity, BQ.body_acceleration,
                    BQ.damper_force, BQ.tyre_force, BQ.dynamic_tyre_load, BQ.current,
                    BQ.command, BQ.out_of_domain, BQ.domain_excess,
                    BQ.measured_body_acceleration, BQ.measured_wheel_acceleration,
                    BQ.measured_deflection, BQ.measured_deflection_rate):  # fmt: skip
            o[col + c] = 0.0
    for c in range(count):
        k = body.corner(c)
        d, rate = body.deflection(b, c, w, BW.x0)
        wheel = Q.wheel + c
        load = w[BW.loads + c * LOAD_SIZE + LOAD.tyre]
        static = b[k + CORNER.static_load]
        o[BQ.suspension_deflection + c], o[BQ.suspension_velocity + c] = d, rate
        o[BQ.tyre_deflection + c] = (
            w[BW.x0 + X.q + wheel] - w[BW.road + c * ROAD_SIZE + ROAD.elevation]
        )
        o[BQ.wheel_velocity + c] = w[BW.x0 + X.dq + wheel]
        o[BQ.wheel_acceleration + c] = w[BW.acc + wheel]
        o[BQ.body_velocity + c] = body.lever_sum(b, k + CORNER.lever, w, BW.x0 + X.dq)
        o[BQ.body_acceleration + c] = body.lever_sum(b, k + CORNER.lever, w, BW.acc)
        o[BQ.damper_force + c] = w[BW.force + c]
        o[BQ.tyre_force + c] = load
        o[BQ.dynamic_tyre_load + c] = (load - static) / static
        o[BQ.current + c], o[BQ.command + c] = w[BW.current + c], w[BW.command + c]
        o[BQ.out_of_domain + c], o[BQ.domain_excess + c] = w[BW.outside + c], w[BW.excess + c]
        # the corner's three sensors: two normal pairs of the car's stream per corner
        n1, n2 = normal_pair(keys[n, BK_SENSOR], np.uint64(READING_PAIRS) * j + np.uint64(2 * c))
        n3, _ = normal_pair(keys[n, BK_SENSOR], np.uint64(READING_PAIRS) * j + np.uint64(2 * c + 1))
        at = bias + c * SENSOR_SIZE  # this corner's offsets
        o[BQ.measured_body_acceleration + c] = (
            o[BQ.body_acceleration + c] + state[n, at + SENSOR.body] + p[noise] * n1
        )
        o[BQ.measured_wheel_acceleration + c] = (
            o[BQ.wheel_acceleration + c] + state[n, at + SENSOR.wheel] + p[noise + 1] * n2
        )
        height = d + state[n, at + SENSOR.height] + p[noise + 2] * n3
        o[BQ.measured_deflection + c] = height
        last = BS.sensor_last + c
        o[BQ.measured_deflection_rate + c] = (
            0.0 if first else (height - state[n, last]) / p[P.period]
        )
        state[n, last] = height
    for j2 in range(BODY_DOF):
        o[BQ.heave + j2] = w[BW.x0 + X.q + j2]
        o[BQ.heave_velocity + j2] = w[BW.x0 + X.dq + j2]
        o[BQ.heave_acceleration + j2] = w[BW.acc + j2]
    seat = seat_acceleration(b, w)
    o[BQ.seat_acceleration] = seat
    o[BQ.weighted_seat_acceleration] = sos_peek(p, P.sos, int(p[P.sos_count]), state, n,
                                                m + BM.wk, seat)  # fmt: skip
    we = int(b[R0 + RIDE.we_count])
    o[BQ.weighted_pitch_acceleration] = sos_peek(b, R0 + RIDE.we_sos, we, state, n,
                                                 m + BM.we_pitch, w[BW.acc + Q.pitch])  # fmt: skip
    o[BQ.weighted_roll_acceleration] = sos_peek(b, R0 + RIDE.we_sos, we, state, n,
                                                m + BM.we_roll, w[BW.acc + Q.roll])  # fmt: skip
    g1, g2 = normal_pair(keys[n, BK_SENSOR], np.uint64(READING_PAIRS) * j + np.uint64(2 * C4))
    gyro_bias = BS.gyro_bias
    o[BQ.measured_pitch_rate] = o[BQ.pitch_rate] + state[n, gyro_bias + GYRO.pitch] + gyro * g1
    o[BQ.measured_roll_rate] = o[BQ.roll_rate] + state[n, gyro_bias + GYRO.roll] + gyro * g2
    o[BQ.action_clipped] = w[BW.clipped]
    o[BQ.time] = state[n, BS.time]


@called
def load(p, b, state, work, n):
    """Car n's state, currents and damper states from its state row into its work rows."""
    w = work[n, 0]
    for j in range(X_SIZE):
        w[BW.x0 + j] = state[n, BS.x + j]
    k, z = int(p[P.damper_states]), int(p[P.work_rk4])
    for c in range(corners(b)):
        w[BW.i0 + c] = state[n, BS.current + c]
        row = work[n, 1 + c]
        for e in range(k):
            row[z + e] = state[n, BS_SIZE + c * k + e]


@called
def store(p, b, state, work, n):
    """Car n's state, currents and damper states back to its state row; whether the state is
    finite and within :data:`~.period.BOUNDS`."""
    w = work[n, 0]
    sane = True
    for j in range(X_SIZE):
        value = w[BW.x0 + j]
        state[n, BS.x + j] = value
        sane = sane and abs(value) < BOUNDS[0 if j < X.dq else 1]
    k, z = int(p[P.damper_states]), int(p[P.work_rk4])
    for c in range(corners(b)):
        state[n, BS.current + c] = w[BW.current + c]
        row = work[n, 1 + c]
        for e in range(k):
            state[n, BS_SIZE + c * k + e] = row[z + e]
            sane = sane and math.isfinite(row[z + e])
    for j in range(body.COORDINATES):
        sane = sane and abs(w[BW.acc + j]) < BOUNDS[2]
    return sane


@called
def rewards(p, b, out, work, n, steps):
    """The reward and its terms to car n's output row: -weight x each term's mean over the
    period's ``steps`` samples."""
    w = work[n, 0]
    total = 0.0
    for j in range(len(TERMS)):
        value = -b[R0 + RIDE.weights + j] * w[BW.terms + j] / steps if steps else 0.0
        out[n, BQ.terms + j] = value
        total += value
    out[n, BQ.reward] = total


@called
def begin(p, b, state, action, work, n):
    """The period's commands from car n's actions (clipped to the action space: flagged and
    counted); the reward sums zeroed."""
    w = work[n, 0]
    clipped = False
    for c in range(corners(b)):
        cmd, clip = command(p, action[n, c])
        w[BW.command + c] = cmd
        clipped = clipped or clip
    w[BW.clipped] = 1.0 if clipped else 0.0
    state[n, BS.metrics + BM.clips] += w[BW.clipped]
    for j in range(len(TERMS)):
        w[BW.terms + j] = 0.0


@called
def finite_actions(action):
    for n in range(action.shape[0]):
        for c in range(action.shape[1]):
            if not math.isfinite(action[n, c]):
                return False
    return True
