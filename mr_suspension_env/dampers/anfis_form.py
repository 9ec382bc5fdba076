"""The kernel form of the ANFIS damper (the interface of :mod:`mr_suspension_env.dampers.forms`):
the network of :class:`~mr_suspension_env.dampers.anfis.AnfisDamper` with its domain strategy
(:mod:`mr_suspension_env.dampers.anfis_domain`), compiled. The simulation core inlines it into
its kernels and the damper's numpy interface runs it over arrays of points
(:func:`forces_at`), so the force has one definition.

With rule weights w_abc = e0_a e1_b e2_c (memberships of displacement, velocity, current),
the network's output sum_abc w (u P + du Q + i R + S) / sum_abc w factors as
(u e0.P'.e1 + du e0.Q'.e1 + e0.T'.e1) / (sum e0 sum e1 sum e2), with the rules contracted over
the current once per current value (``prepare``): P'_ab = sum_c e2_c P_abc, Q'_ab likewise,
T'_ab = sum_c e2_c (i R_abc + S_abc).

The damper's block of the parameter vector is the head :data:`HEAD`, then the MFs of each input
(n centres, then n values 1/(2 sigma^2), in the network's units), then the consequents P, Q,
R, S, each (n2, n0 n1) with the rule pair ab = a n1 + b. The scratch holds e0 (n0), e1 (n1),
sum e2, P', Q', T' (n0 n1 each) and e2 (n2).
"""

from __future__ import annotations

import math

import numpy as np

from mr_suspension_env.base.jit import called, jit
from mr_suspension_env.base.records import DAMPER, offsets
from mr_suspension_env.dampers.anfis_domain import (
    beyond_ring,
    elliptic_radii,
    post_yield_force,
    projection_scale,
    ring_excess,
)
from mr_suspension_env.dampers.base import DamperModel, pack_record

#: The head of the damper's block: the MF counts, then the domain strategy's constants.
HEAD, HEAD_SIZE = offsets(
    "AnfisHead",
    ("n_displacement", 1),  # MFs of displacement (n0)
    ("n_velocity", 1),  # MFs of velocity (n1)
    ("n_current", 1),  # MFs of current (n2)
    ("inv_amplitude", 1),  # 1/X [1/m]
    ("inv_velocity_inner", 1),  # 1/V_in [s/m]
    ("inv_velocity_outer", 1),  # 1/V_out [s/m]
    ("velocity_outer", 1),  # V_out [m/s]
    ("post_yield_damping", 1),  # N s/m
)

#: The published network's MF counts, compiled in as constants so that LLVM can unroll and
#: vectorise the loops over them; any other network's counts are read at run time.
PUBLISHED_SIZES = (5, 6, 3)

#: Smallest sum of one input's memberships taken as it is: below it the memberships are taken
#: again relative to the largest one (the network's output, a ratio, is the same), so that the
#: product of the three sums in the output's denominator cannot underflow.
TINY_COVER = 1e-100


def pack(damper: DamperModel) -> tuple[np.ndarray, int]:
    """The block of an :class:`~mr_suspension_env.dampers.anfis.AnfisDamper` (module
    docstring) and its scratch size."""
    net, dom = damper.network, damper.domain
    n0, n1, n2 = (len(x.center) for x in net.inputs)
    inv_amplitude, inv_velocity_inner, inv_velocity_outer = dom.inverse_axes()
    head = pack_record(
        HEAD,
        HEAD_SIZE,
        n_displacement=n0,
        n_velocity=n1,
        n_current=n2,
        inv_amplitude=inv_amplitude,
        inv_velocity_inner=inv_velocity_inner,
        inv_velocity_outer=inv_velocity_outer,
        velocity_outer=dom.velocity_outer,
        post_yield_damping=damper.post_yield_damping,
    )
    mfs = [np.r_[x.center, 1.0 / (2.0 * np.asarray(x.sigma) ** 2)] for x in net.inputs]
    # consequents (rules, 4), rule index (a n1 + b) n2 + c, as (4, n2, n0 n1)
    pairs = n0 * n1
    coef = np.asarray(net.consequents).T.reshape(4, pairs, n2).transpose(0, 2, 1)
    scratch = n0 + n1 + 1 + 3 * pairs + n2
    return np.concatenate([head, *mfs, coef.ravel()]), scratch


@jit(fastmath=True)
def _memberships(p, sc, x, at, count, base):
    """sc[at:at+count] = Gaussian memberships of x (the MF parameters at p[base:]); returns
    their sum. Far from every centre they are taken relative to the closest one."""
    total = 0.0
    for m in range(count):
        sc[at + m] = math.exp(-((x - p[base + m]) ** 2) * p[base + count + m])
        total += sc[at + m]
    if total >= TINY_COVER:
        return total
    top = -np.inf
    for m in range(count):
        top = max(top, -((x - p[base + m]) ** 2) * p[base + count + m])
    total = 0.0
    for m in range(count):
        sc[at + m] = math.exp(-((x - p[base + m]) ** 2) * p[base + count + m] - top)
        total += sc[at + m]
    return total


@jit(fastmath=True)
def _prepare_sized(p, sc, i, n0, n1, n2):
    pairs = n0 * n1
    base = DAMPER + HEAD_SIZE + 2 * (n0 + n1)  # the current's MFs
    cp = base + 2 * n2  # the consequents P, Q, R, S, each (n2, pairs)
    out = n0 + n1 + 1
    weights = out + 3 * pairs  # the current's memberships
    sc[n0 + n1] = _memberships(p, sc, i, weights, n2, base)
    for ab in range(3 * pairs):
        sc[out + ab] = 0.0
    for c in range(n2):
        w = sc[weights + c]
        q = cp + c * pairs
        for ab in range(pairs):
            sc[out + ab] += w * p[q + ab]
            sc[out + pairs + ab] += w * p[q + n2 * pairs + ab]
            sc[out + 2 * pairs + ab] += w * (
                i * p[q + 2 * n2 * pairs + ab] + p[q + 3 * n2 * pairs + ab]
            )


@jit(fastmath=True)
def _network(p, sc, u, du, n0, n1):
    """The network [N] at u [mm], du [mm/s] and the current of the last ``prepare``."""
    s0 = _memberships(p, sc, u, 0, n0, DAMPER + HEAD_SIZE)
    s1 = _memberships(p, sc, du, n0, n1, DAMPER + HEAD_SIZE + 2 * n0)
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
    return (u * total_p + du * total_q + total_t) * 1e3 / (s0 * s1 * sc[n0 + n1])


@jit(fastmath=True)
def _force_sized(p, sc, d, v, n0, n1):
    """The network with the domain strategy of AnfisDamper, at d [m] and v [m/s]: the force
    [N], whether (d, v) is outside the training ellipse, and its distance from the ring."""
    o = DAMPER
    rho_in, rho_out = elliptic_radii(
        d, v, p[o + HEAD.inv_amplitude], p[o + HEAD.inv_velocity_inner],
        p[o + HEAD.inv_velocity_outer],
    )  # fmt: skip
    scale = projection_scale(rho_in, rho_out)
    u = 1e3 * d / scale  # mm and mm/s at the radial projection onto the ring
    du = 1e3 * v / scale
    force = _network(p, sc, u, du, n0, n1)
    if rho_in < 1.0:  # inside the ring: falls linearly to zero at rest
        force *= rho_in
    post_yield = post_yield_force(v, p[o + HEAD.velocity_outer], p[o + HEAD.post_yield_damping])
    return force + post_yield, beyond_ring(rho_out), ring_excess(rho_in, rho_out)


# The published network's sizes and any other sizes as two compiled functions each, called
# (not inlined) from the kernels: inlining them at every RK4 stage multiplies the compile time.
@called
def _prepare_published(p, sc, i):
    _prepare_sized(p, sc, i, PUBLISHED_SIZES[0], PUBLISHED_SIZES[1], PUBLISHED_SIZES[2])


@called
def _prepare_any(p, sc, i):
    _prepare_sized(p, sc, i, int(p[DAMPER + HEAD.n_displacement]),
                   int(p[DAMPER + HEAD.n_velocity]), int(p[DAMPER + HEAD.n_current]))  # fmt: skip


@called
def _force_published(p, sc, d, v):
    return _force_sized(p, sc, d, v, PUBLISHED_SIZES[0], PUBLISHED_SIZES[1])


@called
def _force_any(p, sc, d, v):
    return _force_sized(p, sc, d, v, int(p[DAMPER + HEAD.n_displacement]),
                        int(p[DAMPER + HEAD.n_velocity]))  # fmt: skip


@jit
def _published(p):
    sizes = (int(p[DAMPER + HEAD.n_displacement]), int(p[DAMPER + HEAD.n_velocity]),
             int(p[DAMPER + HEAD.n_current]))  # fmt: skip
    return sizes == PUBLISHED_SIZES


@jit
def prepare(p, sc, i):
    if _published(p):
        _prepare_published(p, sc, i)
    else:
        _prepare_any(p, sc, i)


@jit
def force(p, sc, d, v, z, rate):
    return _force_published(p, sc, d, v) if _published(p) else _force_any(p, sc, d, v)


@jit
def stiffness(p, sc, d, v):
    return 0.0


@jit
def sliding(p, sc, v, z):
    """No internal states."""


@jit(inline="never")
def forces_at(p, sc, d, v, i, out):
    """out[k] = the force [N] of :func:`force` at d[k] [m], v[k] [m/s] and i[k] [A] (1-d
    arrays), preparing the scratch ``sc`` when the current changes: the damper's numpy
    interface. Compiled in each process on first use and not cached, as numba's cache would
    not follow the functions of other files it compiles."""
    for k in range(d.size):
        if k == 0 or i[k] != i[k - 1]:
            prepare(p, sc, i[k])
        out[k] = force(p, sc, d[k], v[k], 0, 0)[0]
