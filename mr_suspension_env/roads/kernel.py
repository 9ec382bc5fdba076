"""How the compiled core gets each road: the in-kernel forms and their dispatch.

The filter road (:class:`ISO8608Road`) and the flat, sine, bump, pothole and chirp roads are
evaluated inside the kernels from the road block of the parameter vector. Every other road
(recorded profiles, harmonic ISO roads, a user's Road, and subclasses of the above, which may
change the profile) is sampled in numpy at the period's stage times and handed to the kernel.
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import called
from mr_suspension_env.base.records import P
from mr_suspension_env.roads import iso8608, shapes
from mr_suspension_env.roads.base import FlatRoad, Road

#: Road modes: stage inputs from numpy, then the forms evaluated in the kernel.
FROM_NUMPY, FILTER, FLAT, SINE, BUMP, CHIRP = range(6)

_FORMS = {
    iso8608.ISO8608Road: (FILTER, iso8608.pack),
    FlatRoad: (FLAT, lambda p, road: None),
    shapes.SineRoad: (SINE, shapes.pack_sine),
    shapes.BumpRoad: (BUMP, shapes.pack_bump),
    shapes.PotholeRoad: (BUMP, shapes.pack_bump),
    shapes.ChirpRoad: (CHIRP, shapes.pack_chirp),
}


def mode(road: Road) -> int:
    """The road's mode (exact classes only: a subclass may change the profile)."""
    return _FORMS.get(type(road), (FROM_NUMPY, None))[0]


def pack(p: np.ndarray, road: Road) -> None:
    """Write the road's mode and parameters into the vector ``p``."""
    road_mode, write = _FORMS.get(type(road), (FROM_NUMPY, None))
    p[P.road_mode] = road_mode
    if write is not None:
        write(p, road)


@called
def road_at(p, state, keys, road_in, n, j, t):
    """Elevation [m] and velocity [m/s] of car n's road at time t, stage j of the period."""
    road_mode = p[P.road_mode]
    if road_mode == FILTER:
        return iso8608.filter_road_at(p, state, keys, n, t)
    if road_mode == FROM_NUMPY:
        return road_in[n, 0, j], road_in[n, 1, j]
    if road_mode == SINE:
        return shapes.sine_at(p, t)
    if road_mode == BUMP:
        return shapes.bump_at(p, t)
    if road_mode == CHIRP:
        return shapes.chirp_at(p, t)
    return 0.0, 0.0  # flat
