"""A rigid body on suspended corners: the linear model the half and the full car share.

The body has a few degrees of freedom (heave, pitch, roll: ``inertia`` holds the mass and the
moments of inertia); corner i sits where the body moves by ``levers[i] @ q`` (q the body's
coordinates from static equilibrium). Each corner is a quarter car's suspension: a spring at
the wheel, an MR damper at motion ratio r (its force F on the damper axis reaches the wheel as
r F), a tyre, an unsprung mass; ``coupling`` adds springs between the corners' deflections
(anti-roll bars: k (d_left - d_right) on each side). Deflections are positive in extension,
as in the quarter car (:func:`mr_suspension_env.vehicle.linear_state_space`).
"""

from __future__ import annotations

import math

import numpy as np

from mr_suspension_env.dampers.base import FloatArray

#: The per-corner parameters of :func:`linear_model`, by name.
CORNER_FIELDS = ("unsprung_mass", "spring_stiffness", "tyre_stiffness", "tyre_damping",
                 "motion_ratio")  # fmt: skip


def checked(owner: str, name: str, value, pair: bool, allow_zero: bool):
    """``value`` of the parameter ``owner.name``, validated: a finite number (> 0, or >= 0 with
    ``allow_zero``) or, with ``pair``, a (front, rear) pair of them, returned as floats;
    TypeError or ValueError saying what the parameter takes."""
    if isinstance(value, tuple | list) != pair or (pair and len(value) != 2):
        shape = "a (front, rear) pair" if pair else "a number"
        raise TypeError(f"{owner}.{name} must be {shape}; got {value!r}")
    for v in value if pair else (value,):
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise TypeError(f"{owner}.{name} must hold numbers; got {value!r}")
        if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
            rule = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{owner}.{name} must be finite and {rule}; got {v}")
    return tuple(float(v) for v in value) if pair else value


def check_damping(damping, n: int) -> None:
    """ValueError unless ``damping`` holds n finite values >= 0 [N s/m]."""
    values = np.asarray(damping, dtype=float)
    if values.shape != (n,) or not (np.all(np.isfinite(values)) and np.all(values >= 0)):
        raise ValueError(f"damping takes {n} finite values >= 0 N s/m, one a damper; got {damping}")


def linear_model(
    inertia: FloatArray,
    levers: FloatArray,
    corners: dict[str, FloatArray],
    damping: FloatArray,
    coupling: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(A, B, C, D) of the body on its n corners, for python-control.

    ``inertia`` (k,): the body's mass and moments of inertia; ``levers`` (n, k): each corner's
    motion per body coordinate; ``corners``: per-corner arrays (n,) ``unsprung_mass``,
    ``spring_stiffness``, ``tyre_stiffness``, ``tyre_damping``, ``motion_ratio``; ``damping``
    (n,): a linear damper on each damper axis [N s/m]; ``coupling`` (n, n): stiffness between
    the deflections (symmetric).

    States x = (d_1..d_n, the body's k velocities, the n tyre deflections z_u - z_r, the n
    wheel velocities); inputs u = (F_1..F_n, v_r1..v_rn): each damper's extra force and the
    road velocity under each wheel; outputs y = (the body's k accelerations, the n
    deflections, the n tyre deflections, the n dynamic tyre loads N - N_0).
    """
    levers = np.atleast_2d(np.asarray(levers, dtype=float))
    n, k = levers.shape
    mu, ks, kt, ct, r = (np.asarray(corners[name], dtype=float) for name in CORNER_FIELDS)
    c = np.asarray(damping, dtype=float) * r**2  # each damper's damping at its wheel
    stiffness = np.diag(ks) + (np.zeros((n, n)) if coupling is None else np.asarray(coupling))
    size = 3 * n + k
    defl, body, tyre, wheel = (np.arange(0, n), np.arange(n, n + k),
                               np.arange(n + k, 2 * n + k), np.arange(2 * n + k, size))  # fmt: skip
    a, b = np.zeros((size, size)), np.zeros((size, 2 * n))
    # kinematics: d' = levers @ body velocities - v_u; (z_u - z_r)' = v_u - v_r
    a[np.ix_(defl, body)] = levers
    a[defl, wheel] = -1.0
    a[tyre, wheel] = 1.0
    b[tyre, n + np.arange(n)] = -1.0
    # each corner's suspension force on the body, S = -K d - c d' - r F, as rows of x and u
    s_x = np.zeros((n, size))
    s_x[:, defl] = -stiffness
    s_x -= c[:, None] * a[defl]
    s_u = np.zeros((n, 2 * n))
    s_u[:, :n] = -np.diag(r)
    # each tyre's force on its wheel from the road: T = k_t (z_u - z_r) + c_t (v_u - v_r)
    t_x, t_u = np.zeros((n, size)), np.zeros((n, 2 * n))
    t_x[:, tyre] = np.diag(kt)
    t_x[:, wheel] = np.diag(ct)
    t_u[:, n:] = -np.diag(ct)
    a[body] = (levers.T @ s_x) / np.asarray(inertia, dtype=float)[:, None]
    b[body] = (levers.T @ s_u) / np.asarray(inertia, dtype=float)[:, None]
    a[wheel] = (-s_x - t_x) / mu[:, None]
    b[wheel] = (-s_u - t_u) / mu[:, None]
    cmat = np.vstack([a[body], np.eye(size)[defl], np.eye(size)[tyre], -t_x])
    dmat = np.vstack([b[body], np.zeros((2 * n, 2 * n)), -t_u])
    return a, b, cmat, dmat
