"""The ISO 8608 road by harmonic superposition: the class PSD exactly inside its band."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.roads.base import FloatArray, _positive
from mr_suspension_env.roads.iso8608 import ISO8608_N0, ISO8608Base
from mr_suspension_env.roads.spline import interpolate_periodic


class HarmonicISO8608Road(ISO8608Base):
    """Random ISO 8608 road by harmonic superposition: the exact class PSD inside the band.

    Spatial frequencies n_k = k / L over the road length L, amplitudes sqrt(2 G_d(n_k) dn)
    (a cosine of amplitude a has variance a^2 / 2, so a one-sided PSD needs the factor 2) and
    independent uniform phases, summed by an inverse FFT on the grid ``dx``; the slope comes
    from the same sum (spectral derivative). Content is kept between ``n_min`` and ``n_max``
    only. The realisation is periodic with period ``length`` and is stored: the environment
    keeps one per car (memory N x length / dx x 8 bytes), so prefer :class:`ISO8608Road` for
    large batches.

    Args:
        road_class: "A" (very good) to "H" (very poor).
        speed: vehicle speed [m/s].
        length: length of one realisation [m]; beyond it the road repeats.
        n_min, n_max: band of spatial frequencies kept [cycles/m].
    """

    name = "iso8608_harmonic"

    def __init__(
        self,
        road_class: str = "C",
        speed: float = 20.0,
        length: float = 1000.0,
        n_min: float = 0.011,
        n_max: float = 10.0,
    ) -> None:
        super().__init__(road_class, speed, n_min, n_max)
        self.length = _positive("length [m]", length)
        if self.n_min * self.length < 1:
            raise ValueError(
                f"need a length of at least 1/n_min = {1 / self.n_min:.0f} m; got {length}"
            )
        self._z: FloatArray | None = None
        self._slope: FloatArray | None = None

    def psd(self, n: ArrayLike) -> FloatArray:
        """The class's displacement PSD G_d(n) [m^3] (zero outside [n_min, n_max])."""
        n = np.asarray(n, dtype=float)
        inside = (n >= self.n_min) & (n <= self.n_max)
        return np.where(inside, self.g0 * (np.maximum(n, 1e-12) / ISO8608_N0) ** -2.0, 0.0)

    def reset(self, rng: np.random.Generator) -> None:
        samples = math.ceil(self.length / self.dx)
        samples += samples % 2
        dn = 1.0 / (samples * self.dx)
        n = np.arange(samples // 2 + 1) * dn
        amplitude = np.sqrt(2.0 * self.psd(n) * dn)
        phase = rng.uniform(0.0, 2 * math.pi, n.size)
        # z(x_j) = sum_k a_k cos(2 pi n_k x_j + phi_k) = Re sum_k a_k e^{i phi_k} e^{2 pi i k j/N}
        spectrum = amplitude * np.exp(1j * phase)
        self._z = np.fft.irfft(spectrum, samples) * samples / 2.0
        self._z -= self._z[0]  # start level with the car at rest
        self._slope = np.fft.irfft(2j * math.pi * n * spectrum, samples) * samples / 2.0

    @property
    def grid(self) -> tuple[FloatArray, FloatArray]:
        """The realisation: elevation [m] and slope at x = k dx, k = 0..N-1 (periodic)."""
        if self._z is None or self._slope is None:
            raise RuntimeError("call reset(rng) before reading an ISO 8608 road")
        return self._z, self._slope

    def profile(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        return interpolate_periodic(x / self.dx, *self.grid, self.dx)
