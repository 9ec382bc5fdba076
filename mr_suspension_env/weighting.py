"""ISO 2631-1 weightings as a controller runs them on board: Wk (vertical) and We
(rotational) as state space (:func:`weighting_state_space`), and their states over N cars
run on measured accelerations, discretised over the control period
(:class:`WeightingStates`). The shaped LQRs design with the first and feed back the second;
the quarter car's "kalman-wk" observation carries Wk's states. The weightings themselves are
:mod:`mr_suspension_env.metrics`'."""

from __future__ import annotations

import functools

import numpy as np

from mr_suspension_env.metrics import WE, WK, FloatArray, _analog

#: The weightings by name: their ISO 2631-1 parameters.
WEIGHTINGS = {"Wk": WK, "We": WE}


def weighting_state_space(
    weighting: str = "Wk",
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """State space (A, B, C, D) of ISO 2631-1 Wk's (or ``weighting="We"``: We's) high pass
    and weighting stages, without the 100 Hz band limit (it lies above the control rate's
    Nyquist frequency): scipy's controllable canonical form of the analogue weighting."""
    from scipy import signal

    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown weighting {weighting!r}; choose one of {list(WEIGHTINGS)}")
    return signal.tf2ss(*_analog(WEIGHTINGS[weighting], low_pass=False))


@functools.cache
def _weighting_discrete(period: float, weighting: str = "Wk") -> tuple[FloatArray, FloatArray]:
    """(A, b) of :func:`weighting_state_space` over ``period`` [s], zero-order hold: computed
    once per period (the shaped LQR makes new states at every reset), read-only as they are
    shared."""
    from scipy import signal

    a, b, _, _ = weighting_state_space(weighting)
    size = a.shape[0]
    ad, bd, *_ = signal.cont2discrete(
        (a, b, np.eye(size), np.zeros((size, 1))), period, method="zoh"
    )
    bd = bd[:, 0].copy()
    ad.setflags(write=False)
    bd.setflags(write=False)
    return ad, bd


class WeightingStates:
    """The states of :func:`weighting_state_space` (Wk, or We with ``weighting="We"``) run on a
    measured acceleration of N cars, discretised exactly over the control period with the
    reading held (zero-order hold): a weighting a car can compute on board. The shaped LQR
    controllers feed back these states and the "kalman-wk" observation carries them (both
    after the reading of the same step)."""

    def __init__(self, period: float, n: int, weighting: str = "Wk") -> None:
        self.a, self.b = _weighting_discrete(period, weighting)
        self.x = np.zeros((n, self.a.shape[0]))

    def reset(self, cars: np.ndarray | slice = slice(None)) -> None:
        self.x[cars] = 0.0

    def update(self, acceleration: FloatArray) -> FloatArray:
        """Advance by one period with the accelerations (N,) just read [m/s^2, rad/s^2]."""
        self.x = self.x @ self.a.T + np.asarray(acceleration, dtype=float)[:, None] * self.b
        return self.x
