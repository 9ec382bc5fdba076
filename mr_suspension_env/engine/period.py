"""One control period of one car: the only integrator of the package.

A period holds the command (from the action, clipped to the action space) while the coil
current follows it with its first-order lag, integrated exactly; the car and the damper's
internal states advance by ``substeps`` classical Runge-Kutta steps, with the road and the
current evaluated at every stage time. At the start of each RK4 step the running episode
metrics and the reward terms take a sample; at the period's end the car is evaluated once more
for the observation and the info values.

Integrator choice: the ANFIS force is steep near zero velocity (about 130 kN s/m on the damper
axis at 0.8 A), which makes explicit Euler at 1 ms unreliable. RK4 with steps of 2 ms (5 per
default 10 ms control period) changes the RMS body acceleration, deflection and dynamic tyre
load of a 20 s class C run at 20 m/s by at most 0.03 % against a 10 times finer step, at 0,
0.4 and 0.8 A (``tests/envs/test_convergence.py``). Damper models with stiff internal states
(the LuGre z: rate a0 |v|, thousands per second on rough roads) report their stiffness; when
stiffness x step would exceed :data:`STIFF_STEP` at the start of a nominal RK4 step, that
step of that car is split into proportionally more, smaller RK4 steps (metrics and rewards
keep their nominal sample rate). Choosing at every nominal step, not once per period, follows
a state that stiffens within the period (a LuGre damper on ISO class G-H roads). A state that
becomes non-finite or leaves :data:`BOUNDS` makes the step fail with an error.

The damper model comes in as its three compiled functions (``prepare``, ``force``,
``stiffness``: the interface of :mod:`mr_suspension_env.dampers.forms`); the kernels of
:mod:`mr_suspension_env.engine.kernels` name them.
"""

from __future__ import annotations

import math

from mr_suspension_env.base.jit import called, jit
from mr_suspension_env.base.records import S_SIZE, P, S
from mr_suspension_env.engine.observe import measure, quantities
from mr_suspension_env.metrics import CLIPS, add_sample
from mr_suspension_env.roads.kernel import road_at
from mr_suspension_env.vehicle import equations as car

#: Largest (state stiffness x RK4 step) allowed for damper states before the step is refined;
#: RK4 is stable up to 2.78 and accurate well below it.
STIFF_STEP = 1.0
#: What no quarter car on a road reaches, even flying off an ISO class H road at 40 m/s (whose
#: road velocity has an RMS of tens of m/s): body and wheel displacement [m], velocity [m/s]
#: and acceleration [m/s^2] (10,000 g). A state beyond them (or non-finite) is an integration
#: that failed, reported as an error rather than returned as an observation.
BOUNDS = (1e3, 1e3, 1e5)


@jit
def command(p, action):
    """(command [A], clipped) of one action in the configured action mode."""
    physical = p[P.physical] != 0.0
    lo = p[P.current_lo] if physical else -1.0
    hi = p[P.current_hi] if physical else 1.0
    # the action space's float32 bounds lie within float32 rounding (2^-24 relative) of the
    # float64 ones: an action there is the bound, not a clip
    clipped = action < lo - abs(lo) * 2.0**-24 or action > hi + abs(hi) * 2.0**-24
    a = min(max(action, lo), hi)
    if not physical:
        a = p[P.current_lo] + (a + 1.0) * 0.5 * (p[P.current_hi] - p[P.current_lo])
    return a, clipped


@jit
def _along(row, tmp, z, h, rate, k):
    """row[tmp:tmp+k] = row[z:z+k] + h row[rate:rate+k]: a Runge-Kutta stage's damper states."""
    for m in range(k):
        row[tmp + m] = row[z + m] + h * row[rate + m]


@jit
def _rk4(x, h, k1, k2, k3, k4):
    """The classical Runge-Kutta step of x from its four stage derivatives."""
    return x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


@jit(inline="always")  # takes the damper's functions: see base.jit
def evaluate(force, p, sc, z_s, v_s, z_u, v_u, z, rate, road_z, road_v):
    """The car's accelerations and forces at one state, with the damper's states at sc[z:]
    and their rates written to sc[rate:]: (a_s, a_u [m/s^2], damper force, bump stop [N],
    tyre load [N], outside, excess). Arrays travel with offsets, not as views: a view is a
    reference count, shared by the threads of the parallel kernel."""
    d, v = car.damper_motion(p, z_s, v_s, z_u, v_u)
    f_damper, outside, excess = force(p, sc, d, v, z, rate)
    body, wheel, bump, load = car.accelerations(p, z_s, v_s, z_u, v_u, f_damper, road_z, road_v)
    return body, wheel, f_damper, bump, load, outside, excess


@jit(inline="always")  # takes the damper's functions: see base.jit
def _refined(stiffness, p, sc, z_s, v_s, z_u, v_u):
    """RK4 steps per nominal step at this car state, the damper prepared in ``sc``: keeps
    stiffness x step <= STIFF_STEP."""
    d, v = car.damper_motion(p, z_s, v_s, z_u, v_u)
    return max(1, math.ceil(stiffness(p, sc, d, v) * p[P.h] / STIFF_STEP))


@jit(inline="always")  # takes the damper's functions: see base.jit
def refinement(prepare, stiffness, p, state, work, n):
    """RK4 steps per nominal step for car n at the start of its next period."""
    sc = work[n]
    prepare(p, sc, state[n, S.current])
    return _refined(stiffness, p, sc, state[n, S.z_s], state[n, S.v_s], state[n, S.z_u],
                    state[n, S.v_u])  # fmt: skip


@jit
def _stage(p, state, keys, road_in, n, j, offset, t, cmd, i0):
    """Coil current [A] and road (elevation, velocity) at ``offset`` [s] from the period's
    start t; j is the stage's index on the period's grid of stage times (2 per RK4 step and
    the end), which roads sampled in numpy are read at."""
    tau = p[P.coil_time_constant]
    if offset == 0.0:
        i = i0
    elif tau > 0:
        i = cmd + (i0 - cmd) * math.exp(-offset / tau)
    else:
        i = cmd
    road_z, road_v = road_at(p, state, keys, road_in, n, j, t + offset)
    return i, road_z, road_v, t + offset


@jit(inline="always")  # takes the damper's functions: see base.jit
def period(prepare, force, stiffness, p, state, keys, road_in, action, refine, out, work, n):
    """Advance car n by one control period and write its output row; returns 1 if its state
    became non-finite or left its physical bounds (:data:`BOUNDS`), else 0.

    ``refine`` 0 lets the car refine each nominal RK4 step from the state at its start, so
    that a damper state that stiffens within the period is followed; a positive ``refine``
    fixes the refinement for the whole period (roads sampled in numpy need their stage times
    before the step)."""
    row = work[n]
    k = int(p[P.damper_states])
    z = int(p[P.work_rk4])  # offsets in row: the damper states, their stage rates, a stage's
    r1, r2, r3, r4, zt = z + k, z + 2 * k, z + 3 * k, z + 4 * k, z + 5 * k
    q, sums = int(p[P.work_quantities]), int(p[P.work_terms])
    terms = int(p[P.term_table])
    n_terms = int(p[terms])

    cmd, clipped = command(p, action[n])
    state[n, S.metrics + CLIPS] += 1.0 if clipped else 0.0
    x0, x1, x2, x3 = state[n, S.z_s], state[n, S.v_s], state[n, S.z_u], state[n, S.v_u]
    for m in range(k):
        row[z + m] = state[n, S_SIZE + m]
    steps = int(p[P.substeps])
    nominal = p[P.h]
    i0, t = state[n, S.current], state[n, S.time]
    for t_ in range(n_terms):
        row[sums + t_] = 0.0

    i, road_z, road_v, ts = _stage(p, state, keys, road_in, n, 0, 0.0, t, cmd, i0)
    prepare(p, row, i)
    for s in range(steps):
        m = refine
        if m == 0:  # this nominal step's refinement, from the state at its start
            m = _refined(stiffness, p, row, x0, x1, x2, x3)
        h = nominal / m
        h_half = 0.5 * h
        for r in range(m):
            start = s * nominal + r * h
            j = 2 * (s * m + r)
            forces = evaluate(force, p, row, x0, x1, x2, x3, z, r1, road_z, road_v)
            a1, b1 = forces[0], forces[1]
            if r == 0:  # metrics and reward terms sample at the nominal step rate
                quantities(row, q, p, state, n, x0, x1, x2, x3, forces, road_z, i, cmd,
                           clipped, ts)  # fmt: skip
                add_sample(p, P.sos, int(p[P.sos_count]), state, n, S.metrics,
                           a1, x0 - x2, forces[4], p[P.static_load], forces[3] != 0.0,
                           p[P.coil_resistance] * i * i, 1.0 if forces[5] else 0.0)  # fmt: skip
                for t_ in range(n_terms):
                    value = row[q + int(p[terms + 1 + 4 * t_])] / p[terms + 3 + 4 * t_]
                    row[sums + t_] += value * value if p[terms + 4 + 4 * t_] != 0.0 else value
            i, zh, vh, _ = _stage(p, state, keys, road_in, n, j + 1, start + h_half, t, cmd, i0)
            prepare(p, row, i)
            v2s, v2u = x1 + h_half * a1, x3 + h_half * b1
            _along(row, zt, z, h_half, r1, k)
            forces = evaluate(force, p, row, x0 + h_half * x1, v2s, x2 + h_half * x3, v2u, zt,
                              r2, zh, vh)  # fmt: skip
            a2, b2 = forces[0], forces[1]
            v3s, v3u = x1 + h_half * a2, x3 + h_half * b2
            _along(row, zt, z, h_half, r2, k)
            forces = evaluate(force, p, row, x0 + h_half * v2s, v3s, x2 + h_half * v2u, v3u,
                              zt, r3, zh, vh)  # fmt: skip
            a3, b3 = forces[0], forces[1]
            # the period's last stage lies at its end to the last bit
            end = p[P.period] if s == steps - 1 and r == m - 1 else start + h
            i, road_z, road_v, ts = _stage(p, state, keys, road_in, n, j + 2, end, t, cmd, i0)
            prepare(p, row, i)
            v4s, v4u = x1 + h * a3, x3 + h * b3
            _along(row, zt, z, h, r3, k)
            forces = evaluate(force, p, row, x0 + h * v3s, v4s, x2 + h * v3u, v4u, zt, r4,
                              road_z, road_v)  # fmt: skip
            a4, b4 = forces[0], forces[1]
            x0 = _rk4(x0, h, x1, v2s, v3s, v4s)
            x2 = _rk4(x2, h, x3, v2u, v3u, v4u)
            x1 = _rk4(x1, h, a1, a2, a3, a4)
            x3 = _rk4(x3, h, b1, b2, b3, b4)
            for e in range(k):
                row[z + e] = _rk4(row[z + e], h, row[r1 + e], row[r2 + e], row[r3 + e],
                                  row[r4 + e])  # fmt: skip

    state[n, S.z_s], state[n, S.v_s], state[n, S.z_u], state[n, S.v_u] = x0, x1, x2, x3
    sane = _within_bounds(x0, x1, x2, x3)
    for m in range(k):
        state[n, S_SIZE + m] = row[z + m]
        sane = sane and math.isfinite(row[z + m])
    state[n, S.current] = i
    state[n, S.time] = t + p[P.period]
    forces = evaluate(force, p, row, x0, x1, x2, x3, z, r1, road_z, road_v)
    sane = sane and abs(forces[0]) < BOUNDS[2] and abs(forces[1]) < BOUNDS[2]
    quantities(row, q, p, state, n, x0, x1, x2, x3, forces, road_z, i, cmd, clipped,
               t + p[P.period])  # fmt: skip
    measure(row, q, p, state, keys, n, False)
    write_outputs(p, row, q, sums, steps, out, n)
    return 0 if sane else 1


@jit
def _within_bounds(z_s, v_s, z_u, v_u):
    """Whether the car's state is finite and inside :data:`BOUNDS`."""
    return (
        abs(z_s) < BOUNDS[0] and abs(z_u) < BOUNDS[0] and abs(v_s) < BOUNDS[1]
        and abs(v_u) < BOUNDS[1]
    )  # fmt: skip


@jit(inline="always")  # takes the damper's functions: see base.jit
def look(prepare, force, p, state, keys, road_in, out, work, n):
    """Car n's observation and info values at its present state, without stepping (what a
    reset returns); the reward columns are zero."""
    row = work[n]
    k = int(p[P.damper_states])
    z = int(p[P.work_rk4])
    for m in range(k):
        row[z + m] = state[n, S_SIZE + m]
    x0, x1, x2, x3 = state[n, S.z_s], state[n, S.v_s], state[n, S.z_u], state[n, S.v_u]
    i, t = state[n, S.current], state[n, S.time]
    road_z, road_v = road_at(p, state, keys, road_in, n, 0, t)
    prepare(p, row, i)
    forces = evaluate(force, p, row, x0, x1, x2, x3, z, z + k, road_z, road_v)
    q = int(p[P.work_quantities])
    quantities(row, q, p, state, n, x0, x1, x2, x3, forces, road_z, i, i, False, t)
    measure(row, q, p, state, keys, n, True)
    write_outputs(p, row, q, 0, 0, out, n)


@called
def write_outputs(p, row, q, sums, steps, out, n):
    """Out row of car n from the quantities at row[q:] and the reward sums at row[sums:] over
    ``steps`` samples: the observation, the reward, its terms, then the info values (the
    tables of spec)."""
    obs, terms, info = int(p[P.obs_table]), int(p[P.term_table]), int(p[P.info_table])
    n_obs, n_terms, n_info = int(p[obs]), int(p[terms]), int(p[info])
    for k in range(n_obs):
        out[n, k] = row[q + int(p[obs + 1 + 2 * k])] / p[obs + 2 + 2 * k]
    total = 0.0
    for k in range(n_terms):
        value = -p[terms + 2 + 4 * k] * row[sums + k] / steps if steps else 0.0
        out[n, n_obs + 1 + k] = value
        total += value
    out[n, n_obs] = total
    for k in range(n_info):
        out[n, n_obs + 1 + n_terms + k] = row[q + int(p[info + 1 + k])]


@called
def finite_actions(action):
    for n in range(action.shape[0]):
        if not math.isfinite(action[n]):
            return False
    return True


@jit(inline="always")  # takes the damper's functions: see base.jit
def drive(prepare, force, p, d, v, i, z0, substeps, dt, forces, states, work):
    """The test rig: a damper along prescribed motion, without a car.

    ``d`` [m], ``v`` [m/s] and ``i`` [A] are (K, M): K samples ``dt`` [s] apart of M motions;
    the damper states start at ``z0`` (M, k) and advance by ``substeps`` RK4 steps per sample
    interval, the motion and current interpolated linearly in between. Writes the force [N]
    at every sample, from the state there, into ``forces`` (K, M) and the states into
    ``states`` (K, M, k).
    """
    k = int(p[P.damper_states])
    z = int(p[P.work_rk4])  # offsets in work: the states, their stage rates, a stage's
    r1, r2, r3, r4, zt = z + k, z + 2 * k, z + 3 * k, z + 4 * k, z + 5 * k
    h = dt / substeps
    samples = d.shape[0]
    for m in range(d.shape[1]):
        for c in range(k):
            work[z + c] = z0[m, c]
        for s in range(samples):
            for c in range(k):
                states[s, m, c] = work[z + c]
            prepare(p, work, i[s, m])
            forces[s, m] = force(p, work, d[s, m], v[s, m], z, r1)[0]
            if s + 1 == samples or k == 0:
                continue
            for sub in range(substeps):
                a, b, c = sub / substeps, (sub + 0.5) / substeps, (sub + 1) / substeps
                prepare(p, work, (1 - a) * i[s, m] + a * i[s + 1, m])
                force(p, work, (1 - a) * d[s, m] + a * d[s + 1, m],
                      (1 - a) * v[s, m] + a * v[s + 1, m], z, r1)  # fmt: skip
                dd = (1 - b) * d[s, m] + b * d[s + 1, m]
                dv = (1 - b) * v[s, m] + b * v[s + 1, m]
                prepare(p, work, (1 - b) * i[s, m] + b * i[s + 1, m])
                _along(work, zt, z, 0.5 * h, r1, k)
                force(p, work, dd, dv, zt, r2)
                _along(work, zt, z, 0.5 * h, r2, k)
                force(p, work, dd, dv, zt, r3)
                prepare(p, work, (1 - c) * i[s, m] + c * i[s + 1, m])
                _along(work, zt, z, h, r3, k)
                force(p, work, (1 - c) * d[s, m] + c * d[s + 1, m],
                      (1 - c) * v[s, m] + c * v[s + 1, m], zt, r4)  # fmt: skip
                for e in range(k):
                    work[z + e] = _rk4(work[z + e], h, work[r1 + e], work[r2 + e],
                                       work[r3 + e], work[r4 + e])  # fmt: skip


@jit(inline="always")  # takes the damper's functions: see base.jit
def forces(prepare, force, p, d, v, currents, states, out, work):
    """The damper force [N] at displacement d[m] [m], velocity v[m] [m/s] and each current
    currents[m, j] [A], with the internal states states[m, j]: out[m, j] (for the inverse
    model, :mod:`mr_suspension_env.engine.inverse`)."""
    k = int(p[P.damper_states])
    z = int(p[P.work_rk4])
    for m in range(d.shape[0]):
        for j in range(currents.shape[1]):
            for c in range(k):
                work[z + c] = states[m, j, c]
            prepare(p, work, currents[m, j])
            out[m, j] = force(p, work, d[m], v[m], z, z + k)[0]
