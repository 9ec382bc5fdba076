"""The compiled (numba) control period of :class:`~mr_suspension_env.envs.core.QuarterCarBatch`.

One call advances every car by one control period and writes what the environments return:
action to command (clip flags), coil lag, the ISO 8608 shaping-filter road generated as the
car drives (:class:`~mr_suspension_env.roads.ISO8608Road`; the flat, sine, bump and chirp
roads are formulas here too, other roads come as samples from numpy), RK4 sub-steps, the running
episode metrics, the reward terms, the observation and the info values. The physics is the
numpy reference's (:func:`mr_suspension_env.vehicle.evaluate` and the dampers' ``_force`` /
``_state_derivative``) written as per-car scalar code, compiled with ``numba.njit(cache=True)``
(cached on disk after the first run), serially for one car and in parallel over the cars of a
batch. It covers the package's damper classes (AnfisDamper with three inputs and any MF
counts, LuGreDamper, LinearDamper); any other DamperModel runs on the numpy path.
``tests/envs/test_fast.py`` holds both paths equal to 1e-9.

Everything a kernel reads is one flat float64 parameter vector (:func:`pack`) and the batch's
arrays, so a call passes eight arguments: numba's dispatch costs about 60 ns per argument,
which is a fair share of a single environment's step. Nothing allocates inside: each car's
scratch row comes from the caller (``work``), and the serial kernels run without numba's
reference counting (see :func:`_kernel`). The current-dependent part of a damper model (the
ANFIS current memberships, the LuGre parameter polynomials) is prepared once per stage time
and shared by the Runge-Kutta stages at that time.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency; this keeps the library usable
    numba = None

from mr_suspension_env.dampers import AnfisDamper, DamperModel, LinearDamper, LuGreDamper
from mr_suspension_env.dampers.lugre import PARAMETERS
from mr_suspension_env.envs.spec import OBSERVATIONS, REWARD_TERMS
from mr_suspension_env.metrics import CLIPS, MAX_SECTIONS, METRIC_SIZE, add_sample
from mr_suspension_env.roads import (
    BumpRoad,
    ChirpRoad,
    FlatRoad,
    ISO8608Road,
    PotholeRoad,
    Road,
    SineRoad,
    _hermite,
)

AVAILABLE = numba is not None

# ------------------------------------------------------------------ per-car state columns
# 0..3: z_s, v_s, z_u, v_u [m, m/s]
CURRENT = 4  # actual coil current [A]
TIME = 5  # [s]
ROAD = 6  # filter road window: y_k, z_k, y_k+1, z_k+1 and the level offset z(0), at 6..10
METRICS = 11  # the running metrics of mr_suspension_env.metrics, METRIC_SIZE columns
#: The kernels' last evaluation of a period, which is the next period's first: a flag (1 when
#: written), the state it was taken at (z_s, v_s, z_u, v_u, damper state, current, time) and
#: its results (a_s, a_u, bump-stop force, tyre load, damper state rate, outside the domain).
CACHE = METRICS + METRIC_SIZE
CACHE_SIZE = 14
DAMPER = CACHE + CACHE_SIZE  # the damper's internal states (the compiled models have <= 1)
# keys: (N, 2) uint64, the road key and the index k of the window's first node.

# ------------------------------------------------------------------ output columns
OBS = 0  # 5 observation entries
REWARD = 5
TERMS = 6  # comfort, rattle, road_holding, energy
INFO_KEYS = (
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
INFO = 10
OUT_SIZE = INFO + len(INFO_KEYS)

# ------------------------------------------------------------------ parameter vector
(INV_MS, INV_MU, KS, KT, CT, RATIO, HALF, KBS, N0) = range(9)  # vehicle (1/masses)
H, STEPS, PERIOD, TAU, RESISTANCE = range(9, 14)  # nominal sub-step, count, period, coil
ACTION_MODE, I_LO, I_HI = 14, 15, 16  # 0 normalized, 1 physical
OBS_MODE, OBS_SCALE = 17, 18  # 0 sensors, 1 full; 5 scales at 18..22
WEIGHT, REFERENCE, P_MAX = 23, 27, 31  # reward weights and references (4 each)
ROAD_MODE, SPEED, DX, SLOPE_GAIN, PHI, CHOL = 32, 33, 34, 35, 36, 40  # 2x2 at PHI, CHOL
ROAD_ARGS = PHI  # the analytic roads' parameters (up to 8) share the filter's slots
#: Road modes: 0 stage inputs from numpy (recorded profiles, harmonic ISO roads, other Roads),
#: 1 the ISO 8608 shaping filter, then the analytic roads evaluated in the kernel.
ROAD_INPUTS, ROAD_FILTER, ROAD_FLAT, ROAD_SINE, ROAD_BUMP, ROAD_CHIRP = range(6)
SCRATCH = 44  # scratch entries the damper model needs
DECAY = 45  # where the coil decay factors of the nominal stage times start (after the damper's)
SOS_COUNT, SOS, SOS_END = 46, 47, 47 + 6 * MAX_SECTIONS  # Wk sections, 6 coefficients each
DAMPER_PARAMS = SOS_END  # the damper's parameters follow, then the decay factors


def stage_grid(config, refine: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Stage time offsets [s] from a period's start, for ``substeps * refine`` RK4 steps, and the
    coil current's decay factors there: the current at offset s is c + (i0 - c) decay(s) for
    the command c held from the actual current i0 (exactly c after the first stage if the coil
    has no lag)."""
    h = config.control_period / config.substeps / refine
    offsets = np.arange(2 * config.substeps * refine + 1) * (0.5 * h)
    offsets[-1] = config.control_period  # the next period's start, to the last bit
    tau = config.vehicle.coil_time_constant
    decay = np.exp(-offsets / tau) if tau > 0 else (offsets == 0) * 1.0
    return offsets, decay


def pack(config, sos: np.ndarray) -> tuple[tuple | None, np.ndarray]:
    """(kernels, parameter vector) of an EnvConfig with the Wk sections ``sos``.

    ``kernels`` is (serial, parallel) for the damper's class, or None if the damper is not
    one the core compiles (the vector then holds no damper part; the numpy path still uses
    its road part).
    """
    kernels, damper_params, scratch = _pack_damper(config.damper)
    v = config.vehicle
    decay = stage_grid(config)[1]
    p = np.zeros(DAMPER_PARAMS + damper_params.size + decay.size)
    p[:9] = (
        1.0 / v.sprung_mass,
        1.0 / v.unsprung_mass,
        v.spring_stiffness,
        v.tyre_stiffness,
        v.tyre_damping,
        v.motion_ratio,
        v.half_stroke,
        v.bump_stop_stiffness,
        v.static_tyre_load,
    )
    lo, hi = config.damper.current_range
    p[H : RESISTANCE + 1] = (
        config.control_period / config.substeps,
        config.substeps,
        config.control_period,
        v.coil_time_constant,
        v.coil_resistance,
    )
    p[ACTION_MODE : I_HI + 1] = (config.action_mode == "physical", lo, hi)
    p[OBS_MODE] = config.observation == "full"
    p[OBS_SCALE : OBS_SCALE + 5] = [scale for _, _, scale in OBSERVATIONS[config.observation]]
    for k, (name, (_, reference)) in enumerate(REWARD_TERMS.items()):
        p[WEIGHT + k] = config.reward_weights[name]
        p[REFERENCE + k] = reference
    p[P_MAX] = v.coil_resistance * hi**2
    road = config.road
    p[ROAD_MODE] = road_mode(road)
    if type(road) is SineRoad:
        p[ROAD_ARGS : ROAD_ARGS + 2] = (road.amplitude, road.frequency)
    elif type(road) in (BumpRoad, PotholeRoad):
        p[ROAD_ARGS : ROAD_ARGS + 4] = (road.height, road.length, road.start, road.speed)
    elif type(road) is ChirpRoad:
        p[ROAD_ARGS : ROAD_ARGS + 4] = (road.amplitude, road.f0, road.f1, road.duration)
    elif type(road) is ISO8608Road:
        p[SPEED] = road.speed
        p[DX] = road.dx
        p[SLOPE_GAIN] = 2 * math.pi * road.n_max
        p[PHI : PHI + 4] = road.transition.ravel()
        p[CHOL : CHOL + 4] = road.noise.ravel()
    p[SCRATCH] = scratch
    p[SOS_COUNT] = sos.shape[0]
    p[SOS : SOS + sos.size] = sos.ravel()
    p[DAMPER_PARAMS : DAMPER_PARAMS + damper_params.size] = damper_params
    p[DECAY] = DAMPER_PARAMS + damper_params.size
    p[int(p[DECAY]) :] = decay
    return kernels, p


def road_mode(road: Road) -> int:
    """How the kernel gets the road: one of the ROAD_* modes (exact classes only: a subclass
    may change the profile, so it goes through numpy)."""
    modes = {
        ISO8608Road: ROAD_FILTER,
        FlatRoad: ROAD_FLAT,
        SineRoad: ROAD_SINE,
        BumpRoad: ROAD_BUMP,
        PotholeRoad: ROAD_BUMP,
        ChirpRoad: ROAD_CHIRP,
    }
    return modes.get(type(road), ROAD_INPUTS)


def _pack_damper(damper: DamperModel) -> tuple:
    if type(damper) is LinearDamper:
        params = [damper.c_min, damper.c_max, damper.current_range[1]]
        return (_run_linear_1, _run_linear), np.array(params), 1
    if type(damper) is AnfisDamper and len(damper.network.inputs) == 3:
        net, dom = damper.network, damper.domain
        sizes = [len(i.center) for i in net.inputs]
        centers = [np.asarray(i.center, dtype=float) for i in net.inputs]
        widths = [1.0 / (2.0 * np.asarray(i.sigma, dtype=float) ** 2) for i in net.inputs]
        # the network sees (u, du) in mm and mm/s, never outside this box (see _anfis_sized)
        cover = _worst_cover(centers[0], widths[0], 1e3 * dom.amplitude) + _worst_cover(
            centers[1], widths[1], 1e3 * dom.velocity_outer
        )
        head = [
            *sizes,
            1.0 / dom.amplitude,
            1.0 / dom.velocity_inner,
            1.0 / dom.velocity_outer,
            dom.velocity_outer,
            damper.post_yield_damping,
            cover < MIN_COVER,  # at ANFIS_SHIFT
        ]
        mf = [np.concatenate([c, k]) for c, k in zip(centers, widths, strict=True)]
        # consequents (rules, 4) with rule index (a n1 + b) n2 + c -> (4, n2, n0 n1)
        pairs = sizes[0] * sizes[1]
        coef = np.asarray(net.consequents).T.reshape(4, pairs, sizes[2])
        params = np.concatenate([head, *mf, coef.transpose(0, 2, 1).ravel()])
        return (_run_anfis_1, _run_anfis), params, sizes[0] + sizes[1] + 1 + 3 * pairs
    if type(damper) is LuGreDamper:
        params = np.array([damper.polynomials[p] for p in PARAMETERS]).ravel()  # (5, 4)
        return (_run_lugre_1, _run_lugre), params, 5
    return None, np.zeros(0), 0


#: Memberships are exponentials of -k (x - c)^2. When, everywhere the network is evaluated,
#: the largest displacement and the largest velocity exponent sum to at least MIN_COVER, the
#: rule weights cannot underflow and the kernel takes the exponentials as they are; otherwise
#: it subtracts each input's largest exponent first (exact in exact arithmetic either way).
MIN_COVER = -500.0
#: n0, n1, n2, 1/amplitude, 1/v_inner, 1/v_outer, v_outer, post-yield damping, shift flag
ANFIS_HEAD = 9
ANFIS_SHIFT = 8  # the shift flag's index in the head


def _worst_cover(center: np.ndarray, k: np.ndarray, bound: float) -> float:
    """The lowest, over |x| <= bound, of the largest membership exponent -k (x - c)^2, on a
    grid of 20001 points (MIN_COVER's margin to exp's underflow at -708 covers its step)."""
    x = np.linspace(-bound, bound, 20001)
    return float(np.min(np.max(-k[:, None] * (x - center[:, None]) ** 2, axis=0)))


def _njit(function=None, **options):
    if function is None:
        return lambda f: _njit(f, **options)
    if numba is None:  # pragma: no cover
        return function
    # numpy's error model: a division by zero gives inf or nan (caught by the finite-state
    # check) instead of a Python exception, which spares a branch at every division
    return numba.njit(cache=True, error_model="numpy", **options)(function)


# ------------------------------------------------------------------ damper models
# prepare(p, sc, i) stores what depends on the current only in the scratch vector sc;
# force(p, sc, xd, vd, z) returns (force [N], state rate, outside domain, domain excess).
_LOG2E = 1.4426950408889634
_LN2_HI = 0.6931471803691238  # ln 2 in two parts (fdlibm's): k _LN2_HI is exact for |k| < 2^20
_LN2_LO = 1.9082149292705877e-10
_EXP_C = tuple(1.0 / math.factorial(k) for k in range(13))


@_njit(fastmath=True, inline="always")
def _exp_lanes(sc, size):
    """sc[:size] = exp(sc[:size]) for arguments <= 0, in one loop of independent lanes.

    exp(x) = 2^k e^r with k = round(x / ln 2) and |r| <= ln(2) / 2; e^r by its Taylor
    polynomial of degree 12 in Estrin's form (truncation below 2e-16 relative), 2^k from its
    bits, written through the int64 view of sc. Arguments below -708 count as -708 (exp(-708)
    is 3.3e-308, just above the smallest normal double). Within 3e-14 relative of libm's exp
    over [-708, 0] (tests/envs/test_fast.py); libm's exp is a call per value, and the 11
    memberships of one force evaluation waited for those calls one after another.
    """
    bits = sc.view(np.int64)
    c = _EXP_C
    for m in range(size):
        x = max(sc[m], -708.0)
        k = math.floor(x * _LOG2E + 0.5)
        r = (x - k * _LN2_HI) - k * _LN2_LO
        r2 = r * r
        r4 = r2 * r2
        q0 = (1.0 + r) + (c[2] + c[3] * r) * r2
        q1 = (c[4] + c[5] * r) + (c[6] + c[7] * r) * r2
        q2 = (c[8] + c[9] * r) + (c[10] + c[11] * r) * r2
        poly = (q0 + q1 * r4) + (q2 + c[12] * r4) * (r4 * r4)
        bits[m] = (np.int64(k) + 1023) << 52
        sc[m] = poly * sc[m]


@_njit(fastmath=True, inline="always")
def _memberships(p, sc, u, du, n0, n1):
    """Gaussian memberships of u into sc[:n0] and of du into sc[n0:n0+n1], each over that of
    its closest centre if the network needs it (see MIN_COVER); returns their two sums."""
    base = DAMPER_PARAMS + ANFIS_HEAD
    for m in range(n0):
        sc[m] = -((u - p[base + m]) ** 2) * p[base + n0 + m]
    base += 2 * n0
    for m in range(n1):
        sc[n0 + m] = -((du - p[base + m]) ** 2) * p[base + n1 + m]
    if p[DAMPER_PARAMS + ANFIS_SHIFT] != 0.0:
        top0 = -np.inf
        for m in range(n0):
            top0 = max(top0, sc[m])
        top1 = -np.inf
        for m in range(n0, n0 + n1):
            top1 = max(top1, sc[m])
        for m in range(n0):
            sc[m] -= top0
        for m in range(n0, n0 + n1):
            sc[m] -= top1
    _exp_lanes(sc, n0 + n1)
    s0 = 0.0
    for m in range(n0):
        s0 += sc[m]
    s1 = 0.0
    for m in range(n0, n0 + n1):
        s1 += sc[m]
    return s0, s1


@_njit(fastmath=True, inline="always")
def _anfis_prepare_sized(p, sc, i, n0, n1, n2):
    """Contract the rules over the current. With e2 the current memberships, for every
    (displacement, velocity) MF pair ab: P'_ab = sum_c e2_c P_abc, Q'_ab likewise and
    T'_ab = sum_c e2_c (i R_abc + S_abc); with sum e2 they are all the current contributes.
    Scratch layout: e0 (n0), e1 (n1), sum e2, then P', Q', T' (n0 n1 each)."""
    o = DAMPER_PARAMS
    pairs = n0 * n1
    base = o + ANFIS_HEAD + 2 * (n0 + n1)
    top = -np.inf
    for c in range(n2):
        top = max(top, -((i - p[base + c]) ** 2) * p[base + n2 + c])
    cp = base + 2 * n2  # consequents as (4, n2, pairs): P, Q, R, S
    out = n0 + n1 + 1
    for ab in range(3 * pairs):
        sc[out + ab] = 0.0
    total = 0.0
    for c in range(n2):
        w = math.exp(-((i - p[base + c]) ** 2) * p[base + n2 + c] - top)
        total += w
        q = cp + c * pairs
        for ab in range(pairs):
            sc[out + ab] += w * p[q + ab]
            sc[out + pairs + ab] += w * p[q + n2 * pairs + ab]
            t = i * p[q + 2 * n2 * pairs + ab] + p[q + 3 * n2 * pairs + ab]
            sc[out + 2 * pairs + ab] += w * t
    sc[n0 + n1] = total


@_njit(fastmath=True, inline="always")
def _anfis_sized(p, sc, xd, vd, n0, n1):
    """The ANFIS damper with its domain strategy (see AnfisDamper). With rule weights
    w_abc = e0_a e1_b e2_c, the output sum_abc w (u P + du Q + i R + S) / sum_abc w is
    (u e0.P'.e1 + du e0.Q'.e1 + e0.T'.e1) / (sum e0 sum e1 sum e2), see _anfis_prepare."""
    o = DAMPER_PARAMS
    sd = xd * p[o + 3]
    s_in = vd * p[o + 4]
    s_out = vd * p[o + 5]
    rho_in = math.sqrt(sd * sd + s_in * s_in)  # no overflow here: cheaper than hypot
    rho_out = math.sqrt(sd * sd + s_out * s_out)
    inner = rho_in < 1.0
    scale = rho_out if rho_out > 1.0 else 1.0
    if inner and rho_in > 0.0:
        scale = rho_in
    gain = 1e3 / scale
    u = gain * xd
    du = gain * vd
    s0, s1 = _memberships(p, sc, u, du, n0, n1)
    pairs = n0 * n1
    total_p = 0.0
    total_q = 0.0
    total_t = 0.0
    for a in range(n0):
        row = n0 + n1 + 1 + a * n1
        rp = 0.0
        rq = 0.0
        rt = 0.0
        for b in range(n1):
            w = sc[n0 + b]
            rp += sc[row + b] * w
            rq += sc[row + pairs + b] * w
            rt += sc[row + 2 * pairs + b] * w
        total_p += sc[a] * rp
        total_q += sc[a] * rq
        total_t += sc[a] * rt
    norm = 1e3 / (s0 * s1 * sc[n0 + n1])  # ready before the sums are: off the critical path
    force = (u * total_p + du * total_q + total_t) * norm
    if inner:
        force *= rho_in
    v_out = p[o + 6]
    excess = vd - min(max(vd, -v_out), v_out)
    domain_excess = max(rho_out - 1.0, 0.0) + max(1.0 - rho_in, 0.0)
    return force + p[o + 7] * excess, 0.0, rho_out > 1.0, domain_excess


# The published network's MF counts as constants: with them LLVM unrolls and vectorises the
# loops (about 10 times faster than with counts read from the parameter vector); any other
# network runs the same code with its counts read at run time.
PUBLISHED_SIZES = (5, 6, 3)


@_njit(fastmath=True, _nrt=False)
def _anfis_prepare(p, sc, i):
    o = DAMPER_PARAMS
    n0, n1, n2 = int(p[o]), int(p[o + 1]), int(p[o + 2])
    if n0 == PUBLISHED_SIZES[0] and n1 == PUBLISHED_SIZES[1] and n2 == PUBLISHED_SIZES[2]:
        _anfis_prepare_sized(p, sc, i, PUBLISHED_SIZES[0], PUBLISHED_SIZES[1], PUBLISHED_SIZES[2])
    else:
        _anfis_prepare_sized(p, sc, i, n0, n1, n2)


@_njit(fastmath=True, _nrt=False)
def _anfis(p, sc, xd, vd, z):
    o = DAMPER_PARAMS
    n0, n1, n2 = int(p[o]), int(p[o + 1]), int(p[o + 2])
    if n0 == PUBLISHED_SIZES[0] and n1 == PUBLISHED_SIZES[1] and n2 == PUBLISHED_SIZES[2]:
        return _anfis_sized(p, sc, xd, vd, PUBLISHED_SIZES[0], PUBLISHED_SIZES[1])
    return _anfis_sized(p, sc, xd, vd, n0, n1)


@_njit(inline="always")
def _linear_prepare(p, sc, i):
    o = DAMPER_PARAMS
    sc[0] = p[o] + (p[o + 1] - p[o]) * i / p[o + 2]


@_njit(inline="always")
def _linear(p, sc, xd, vd, z):
    return sc[0] * vd, 0.0, False, 0.0


@_njit(inline="always")
def _lugre_prepare(p, sc, i):
    """A, B, C, alpha, a0 (paper units) by Horner's rule."""
    o = DAMPER_PARAMS
    for k in range(5):
        q = o + 4 * k
        sc[k] = ((p[q] * i + p[q + 1]) * i + p[q + 2]) * i + p[q + 3]


@_njit(inline="always")
def _lugre(p, sc, xd, vd, z):
    """The LuGre damper in paper units (kN, mm, mm/s) inside."""
    v_mm = 1e3 * vd
    z_mm = 1e3 * z
    z_dot = v_mm - sc[4] * abs(v_mm) * z_mm
    sign = 1.0 if v_mm > 0 else (-1.0 if v_mm < 0 else 0.0)
    viscous = sc[2] * sign * abs(v_mm) ** sc[3]
    return 1e3 * (sc[0] * z_dot + sc[1] * z_mm + viscous), 1e-3 * z_dot, False, 0.0


# ------------------------------------------------------------------ vehicle and road
@_njit(inline="always")
def _car(force, p, sc, x0, x1, x2, x3, z, zr, vr):
    """Accelerations and forces of one car: (a_s, a_u, F_d, F_bs, N, z rate, out, excess)."""
    r = p[RATIO]
    xd = r * (x0 - x2)
    vd = r * (x1 - x3)
    f_d, rate, outside, excess = force(p, sc, xd, vd, z)
    over = abs(xd) - p[HALF]
    f_bs = p[KBS] * (1.0 if xd > 0 else -1.0) * over if over > 0 else 0.0
    suspension = p[KS] * (x0 - x2) + r * (f_d + f_bs)
    tyre = min(p[KT] * (x2 - zr) + p[CT] * (x3 - vr), p[N0])
    load = p[N0] - tyre
    a_s, a_u = -suspension * p[INV_MS], (suspension - tyre) * p[INV_MU]
    return a_s, a_u, f_d, f_bs, load, rate, outside, excess


@_njit(inline="always")
def _road_at(p, state, keys, n, t):
    """Elevation [m] and velocity [m/s] of car n's filter road at time t (non-decreasing per
    car), moving its window of two filter nodes forward as needed."""
    u = p[SPEED] * t / p[DX]
    k = np.uint64(math.floor(u))
    while keys[n, 1] < k:
        node = keys[n, 1] + np.uint64(2)
        w1, w2 = _normal_pair(keys[n, 0], node)
        y, zf = state[n, ROAD + 2], state[n, ROAD + 3]
        state[n, ROAD], state[n, ROAD + 1] = y, zf
        state[n, ROAD + 2] = p[PHI] * y + p[CHOL] * w1
        state[n, ROAD + 3] = p[PHI + 2] * y + p[PHI + 3] * zf + p[CHOL + 2] * w1 + p[CHOL + 3] * w2
        keys[n, 1] += np.uint64(1)
    gain = p[SLOPE_GAIN]
    y0, z0, y1, z1 = state[n, ROAD], state[n, ROAD + 1], state[n, ROAD + 2], state[n, ROAD + 3]
    offset = state[n, ROAD + 4]
    e, g = _hermite(
        u - np.float64(k), z0 - offset, z1 - offset, gain * (y0 - z0), gain * (y1 - z1), p[DX]
    )
    return e, p[SPEED] * g


_GAMMA = 0x9E3779B97F4A7C15


@_njit(inline="always")
def _splitmix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@_njit(inline="always")
def _normal_pair(key, j):
    """Pair j of the stream ``key``: a scalar copy of :func:`mr_suspension_env.roads.normal_pairs`
    (tests/envs/test_fast.py holds the core's road equal to the road object's)."""
    gamma = np.uint64(_GAMMA)
    state = key + (np.uint64(2) * j + np.uint64(1)) * gamma
    u1 = np.float64((_splitmix(state) >> np.uint64(11)) + np.uint64(1)) * 2.0**-53
    u2 = np.float64(_splitmix(state + gamma) >> np.uint64(11)) * 2.0**-53
    radius = math.sqrt(-2.0 * math.log(u1))
    return radius * math.cos(2 * math.pi * u2), radius * math.sin(2 * math.pi * u2)


@_njit(inline="always")
def _analytic_road(p, mode, t):
    """Elevation [m] and velocity [m/s] at time t of the flat, sine, bump (or pothole) and
    chirp roads, the formulas of mr_suspension_env.roads."""
    q = ROAD_ARGS
    if mode == ROAD_SINE:
        omega = 2 * math.pi * p[q + 1]
        return p[q] * math.sin(omega * t), p[q] * omega * math.cos(omega * t)
    if mode == ROAD_BUMP:
        height, length, start, speed = p[q], p[q + 1], p[q + 2], p[q + 3]
        x = speed * t
        if x < start or x > start + length:
            return 0.0, 0.0
        phase = 2 * math.pi * (x - start) / length
        slope = math.pi * height / length * math.sin(phase)
        return 0.5 * height * (1 - math.cos(phase)), speed * slope
    if mode == ROAD_CHIRP:
        amplitude, f0, f1, duration = p[q], p[q + 1], p[q + 2], p[q + 3]
        rate = (f1 - f0) / duration
        tc = min(t, duration)
        phase = 2 * math.pi * (f0 * tc + 0.5 * rate * tc**2 + f1 * (t - tc))
        frequency = f0 + rate * tc if t < duration else f1
        return amplitude * math.sin(phase), amplitude * 2 * math.pi * frequency * math.cos(phase)
    return 0.0, 0.0  # flat


@_njit
def sample_road(p, state, keys, times, out_z, out_v):
    """Filter-road elevation and velocity of every car at times (N, K), non-decreasing per row
    and not before the cars' windows (for the numpy path; the kernels sample inline)."""
    for n in range(times.shape[0]):
        for j in range(times.shape[1]):
            out_z[n, j], out_v[n, j] = _road_at(p, state, keys, n, times[n, j])


# ------------------------------------------------------------------ the control period
@_njit(inline="always")
def _command(p, a):
    """(command [A], clipped) of one action, as spec.command_from_action."""
    physical = p[ACTION_MODE] != 0.0
    lo_a = p[I_LO] if physical else -1.0
    hi_a = p[I_HI] if physical else 1.0
    clipped = a < lo_a or a > hi_a
    a = min(max(a, lo_a), hi_a)
    if not physical:
        a = p[I_LO] + (a + 1.0) * 0.5 * (p[I_HI] - p[I_LO])
    return a, clipped


@_njit(inline="always")
def _stage_inputs(p, state, keys, road_in, n, j, t, cmd, i0, h_half, refine):
    """Coil current and road at stage time index j (offset j h/2 from the period start t, the
    last one the period itself, as in stage_grid); the current at j = 0 is i0 itself, the
    nominal grid's decay factors are stored, a refined grid's are computed."""
    last = 2 * int(p[STEPS]) * refine
    offset = j * h_half if j < last else p[PERIOD]
    tau = p[TAU]
    if j == 0:
        i = i0
    elif refine == 1:
        i = cmd + (i0 - cmd) * p[int(p[DECAY]) + j]
    elif tau > 0:
        i = cmd + (i0 - cmd) * math.exp(-offset / tau)
    else:
        i = cmd
    mode = p[ROAD_MODE]
    if mode == ROAD_FILTER:
        zr, vr = _road_at(p, state, keys, n, t + offset)
    elif mode == ROAD_INPUTS:
        zr, vr = road_in[n, 0, j], road_in[n, 1, j]
    else:
        zr, vr = _analytic_road(p, mode, t + offset)
    return i, zr, vr


@_njit(inline="always")
def _period(force, prepare, p, state, keys, road_in, action, refine, out, work, n):
    """One control period of car n: state, metrics and its output row, in place.

    ``work[n]`` is the car's scratch row. Returns 1 if the car's state became non-finite, else 0.
    """
    steps = int(p[STEPS])
    h = p[H] / refine
    h_half = 0.5 * h
    sc = work[n]
    cmd, clipped = _command(p, np.float64(action[n]))
    state[n, METRICS + CLIPS] += 1.0 if clipped else 0.0
    has_state = state.shape[1] > DAMPER
    x0, x1, x2, x3 = state[n, 0], state[n, 1], state[n, 2], state[n, 3]
    zz = state[n, DAMPER] if has_state else 0.0
    i0, t = state[n, CURRENT], state[n, TIME]
    static = p[N0]
    c_acc = 0.0
    c_defl = 0.0
    c_tyre = 0.0
    c_power = 0.0
    c = CACHE
    cached = (
        state[n, c] == 1.0
        and state[n, c + 1] == x0
        and state[n, c + 2] == x1
        and state[n, c + 3] == x2
        and state[n, c + 4] == x3
        and state[n, c + 5] == zz
        and state[n, c + 6] == i0
        and state[n, c + 7] == t
    )
    i, zr, vr = _stage_inputs(p, state, keys, road_in, n, 0, t, cmd, i0, h_half, refine)
    if not cached:
        prepare(p, sc, i)
    for s in range(steps * refine):
        j = 2 * s
        # the previous period ended here: its last evaluation is this one (taken here, not
        # before the loop, where as loop-carried values they made numba's parallel compile
        # of the kernels 2.6 times longer)
        if s == 0 and cached:
            a1, b1, fbs, load = state[n, c + 8], state[n, c + 9], state[n, c + 10], state[n, c + 11]
            r1, out1 = state[n, c + 12], state[n, c + 13] != 0.0
        else:
            a1, b1, _, fbs, load, r1, out1, _ = _car(force, p, sc, x0, x1, x2, x3, zz, zr, vr)
        if s % refine == 0:  # metrics and reward sample at the nominal sub-step rate
            power = p[RESISTANCE] * i * i
            d = x0 - x2
            dyn = (load - static) / static
            c_acc += a1 * a1
            c_defl += d * d
            c_tyre += dyn * dyn
            c_power += power
            add_sample(p[SOS:SOS_END], int(p[SOS_COUNT]), state, n, METRICS,
                       a1, d, load, static, fbs != 0.0, power, 1.0 if out1 else 0.0)  # fmt: skip
        i, zr_h, vr_h = _stage_inputs(p, state, keys, road_in, n, j + 1, t, cmd, i0, h_half, refine)
        prepare(p, sc, i)
        v2s, v2u = x1 + h_half * a1, x3 + h_half * b1
        a2, b2, _, _, _, r2, _, _ = _car(
            force, p, sc, x0 + h_half * x1, v2s, x2 + h_half * x3, v2u, zz + h_half * r1,
            zr_h, vr_h,
        )  # fmt: skip
        v3s, v3u = x1 + h_half * a2, x3 + h_half * b2
        a3, b3, _, _, _, r3, _, _ = _car(
            force, p, sc, x0 + h_half * v2s, v3s, x2 + h_half * v2u, v3u, zz + h_half * r2,
            zr_h, vr_h,
        )  # fmt: skip
        i, zr, vr = _stage_inputs(p, state, keys, road_in, n, j + 2, t, cmd, i0, h_half, refine)
        prepare(p, sc, i)
        v4s, v4u = x1 + h * a3, x3 + h * b3
        a4, b4, _, _, _, r4, _, _ = _car(
            force, p, sc, x0 + h * v3s, v4s, x2 + h * v3u, v4u, zz + h * r3, zr, vr
        )
        x0 = x0 + (h / 6) * (x1 + 2 * v2s + 2 * v3s + v4s)
        x2 = x2 + (h / 6) * (x3 + 2 * v2u + 2 * v3u + v4u)
        x1 = x1 + (h / 6) * (a1 + 2 * a2 + 2 * a3 + a4)
        x3 = x3 + (h / 6) * (b1 + 2 * b2 + 2 * b3 + b4)
        zz = zz + (h / 6) * (r1 + 2 * r2 + 2 * r3 + r4)
    # the period's end: what the observation needs, and the next period's first evaluation
    a, b, fd, fbs, load, rate, outside, excess = _car(force, p, sc, x0, x1, x2, x3, zz, zr, vr)
    state[n, 0], state[n, 1], state[n, 2], state[n, 3] = x0, x1, x2, x3
    if has_state:
        state[n, DAMPER] = zz
    state[n, CURRENT] = i
    state[n, TIME] = t + p[PERIOD]
    key = (1.0, x0, x1, x2, x3, zz, i, t + p[PERIOD])
    for k in range(8):
        state[n, c + k] = key[k]
    state[n, c + 8], state[n, c + 9], state[n, c + 10], state[n, c + 11] = a, b, fbs, load
    state[n, c + 12], state[n, c + 13] = rate, 1.0 if outside else 0.0
    # reward terms: -(weight) mean over the nominal sub-steps of (quantity / reference)^2
    terms = (c_acc, c_defl, c_tyre, c_power)
    total = 0.0
    for k in range(4):
        mean = terms[k] / steps
        value = mean / p[P_MAX] if k == 3 else mean / p[REFERENCE + k] ** 2
        out[n, TERMS + k] = -p[WEIGHT + k] * value
        total += out[n, TERMS + k]
    out[n, REWARD] = total
    scale = OBS_SCALE
    if p[OBS_MODE] == 0.0:
        obs = (a, b, x0 - x2, x1 - x3, i)
    else:
        obs = (x0 - x2, x1, x2 - zr, x3, i)
    for k in range(5):
        out[n, OBS + k] = obs[k] / p[scale + k]
    flags = (1.0 if outside else 0.0, 1.0 if clipped else 0.0)
    info = (a, b, x0 - x2, load, i, cmd, fd, flags[0], excess, flags[1], t + p[PERIOD])
    for k in range(len(info)):
        out[n, INFO + k] = info[k]
    finite = math.isfinite(x0 + x1 + x2 + x3 + zz)
    return 0 if finite else 1


@_njit(inline="always")
def _bad_actions(action):
    bad = 0
    for n in range(action.shape[0]):
        if not math.isfinite(action[n]):
            bad += 1
    return bad


def entry_point(kernel, args: tuple):
    """The compiled entry of ``kernel`` for the types of ``args`` (compiled or loaded from the
    cache if needed), or ``kernel`` itself if this numba does not hand one out. The entry
    converts its arguments without checking their types: call it only with arguments of
    these types."""
    try:
        run = kernel.compile(tuple(numba.typeof(a) for a in args))
    except Exception:  # pragma: no cover - another numba's internals: keep the dispatcher
        return kernel
    return run if callable(run) else kernel


def _kernel(function):
    """A serial kernel compiled without numba's reference counting (``_nrt=False``): every
    array comes from the caller (``work`` is the (N, SCRATCH) scratch). With the counting on,
    the atomic increments and decrements of the arrays handed to the damper functions held
    about half of a single car's period (sampled with gdb; the ANFIS period went from 4.9 to
    3.4 us without them). numba's parallel loops need the counting, so those keep it.
    ``_nrt`` is a private numba option (accepted by the numba 0.68 this was measured with)."""
    return _njit(function, _nrt=False)


# One pair of kernels per damper class (serial for one car, parallel over the cars): numba
# cannot cache a kernel that takes the damper's functions as arguments, so each names its
# damper as a global. They return -1 (nothing done) if an action is not finite, else the
# number of cars whose state became non-finite.
@_kernel
def _run_anfis_1(p, state, keys, road_in, action, refine, out, work):
    if _bad_actions(action):
        return -1
    return _period(_anfis, _anfis_prepare, p, state, keys, road_in, action, refine, out, work, 0)


@_njit(parallel=True)
def _run_anfis(p, state, keys, road_in, action, refine, out, work):
    if _bad_actions(action):
        return -1
    bad = 0
    for n in numba.prange(state.shape[0]):
        bad += _period(
            _anfis, _anfis_prepare, p, state, keys, road_in, action, refine, out, work, n
        )
    return bad


@_kernel
def _run_linear_1(p, state, keys, road_in, action, refine, out, work):
    if _bad_actions(action):
        return -1
    return _period(_linear, _linear_prepare, p, state, keys, road_in, action, refine, out, work, 0)


@_njit(parallel=True)
def _run_linear(p, state, keys, road_in, action, refine, out, work):
    if _bad_actions(action):
        return -1
    bad = 0
    for n in numba.prange(state.shape[0]):
        bad += _period(
            _linear, _linear_prepare, p, state, keys, road_in, action, refine, out, work, n
        )
    return bad


@_kernel
def _run_lugre_1(p, state, keys, road_in, action, refine, out, work):
    if _bad_actions(action):
        return -1
    return _period(_lugre, _lugre_prepare, p, state, keys, road_in, action, refine, out, work, 0)


@_njit(parallel=True)
def _run_lugre(p, state, keys, road_in, action, refine, out, work):
    if _bad_actions(action):
        return -1
    bad = 0
    for n in numba.prange(state.shape[0]):
        bad += _period(
            _lugre, _lugre_prepare, p, state, keys, road_in, action, refine, out, work, n
        )
    return bad
