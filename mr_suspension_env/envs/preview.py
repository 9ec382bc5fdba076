"""The road-preview sensor of N cars: the road elevation ahead of each wheel
(:class:`~mr_suspension_env.sensors.PreviewSpec`), read in numpy after the core's step.

Each car's reading is its own road, the one the core drives: the filter road's realisation is
generated from the car's road key over the whole episode and the horizon ahead at its reset
(about 260 kB a car for a 20 s episode at 20 m/s: :func:`~mr_suspension_env.roads.iso8608.
filter_nodes`, the nodes the core's window steps through), the roads sampled in numpy come
from the batch's :class:`~mr_suspension_env.envs.batch.RoadBatch`, and the core's
deterministic roads (flat, sine, bump, pothole, chirp) from their numpy profile, the same for
every car. The noise is the car's sensor stream (its key, pair numbers from
:data:`NOISE_STREAM` on), so a seed fixes it with the other sensors' noise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mr_suspension_env.base.random import normal_pairs
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs.spec import EnvConfig
from mr_suspension_env.roads import interpolate_periodic
from mr_suspension_env.roads.iso8608 import filter_nodes
from mr_suspension_env.roads.spline import hermite
from mr_suspension_env.roads.tracks import ELEVATION, SLOPE

#: The first pair number of the preview's noise in a car's sensor stream: far beyond the pairs
#: of the other sensors' readings (one a period).
NOISE_STREAM = 2**62


class RoadPreview:
    """The preview readings [m] of N cars of one configuration: ``filter_road`` if the core
    generates the road (the ISO 8608 filter road), ``roads`` the batch's RoadBatch if its
    roads are sampled in numpy, neither for the core's deterministic roads."""

    def __init__(
        self, config: EnvConfig, n_cars: int, filter_road: bool, roads: Any = None
    ) -> None:
        self.spec, self.road, self.roads = config.preview, config.road, roads
        self.filter = filter_road
        if self.filter:  # every node the wheel and the horizon reach in an episode
            reach = self.road.speed * (config.episode_length + self.spec.horizon + 1.0)
            self.nodes = math.ceil(reach / self.road.dx) + 2
            self._z = np.zeros((n_cars, self.nodes))
            self._slope = np.zeros((n_cars, self.nodes))
        self._keys = np.zeros(n_cars, dtype=np.uint64)
        self._readings = np.zeros(n_cars, dtype=np.uint64)

    def reset(self, cars: np.ndarray, road_keys: np.ndarray, sensor_keys: np.ndarray) -> None:
        """New episodes for ``cars``: their roads' and sensors' keys."""
        if self.filter:
            for car, key in zip(cars, road_keys, strict=True):
                y, z = filter_nodes(self.road, self.nodes, int(key))
                self._z[car] = z - z[0]  # the road starts level, as in the core
                self._slope[car] = self.road.gain * (y - z)
        self._keys[cars] = sensor_keys
        self._readings[cars] = 0

    def read(self, times: FloatArray, cars: np.ndarray | slice) -> FloatArray:
        """(k, points): the readings of ``cars`` at their times ``times`` (k,) [s]."""
        spec = self.spec
        ahead = np.asarray(times, dtype=float)[:, None] + spec.times
        if self.filter:
            index = self.road.speed * ahead / self.road.dx
            elevation = interpolate_periodic(index, self._z[cars], self._slope[cars], self.road.dx)[
                0
            ]
        elif self.roads is not None:  # sampled for all cars (their road copies), then chosen
            every = np.zeros((self.roads.n, spec.points))
            every[cars] = ahead
            elevation = self.roads.sample(every)[cars, 0]
        else:
            elevation = self.road.elevation(ahead)
        if spec.noise == 0.0:
            return elevation
        keys, count = self._keys[cars], self._readings[cars]
        pairs = (
            NOISE_STREAM
            + count[:, None] * np.uint64(spec.points)
            + np.arange(spec.points, dtype=np.uint64)
        )
        self._readings[cars] += np.uint64(1)
        return elevation + spec.noise * normal_pairs(keys[:, None], pairs)[0]


class TrackPreview:
    """The road-preview sensor of N half or full cars: the elevation [m] ahead of every wheel
    at the spec's times, from the car's road grid (the road its wheels meet), each reading
    with white noise from the car's sensor stream, as :class:`RoadPreview`'s.

    A rear wheel's road is the front wheel's a wheelbase later: a car knows it from its front
    sensor's earlier readings. The sensor gives it as a reading of its own, with noise drawn
    afresh (a car remembering its front readings would repeat their noise)."""

    def __init__(self, config: Any, n_cars: int) -> None:
        self.spec, self.speed, self.dx = config.preview, config.road.speed, config.road.dx
        self.tracks, self.behind = config.wheel_tracks
        self._readings = np.zeros(n_cars, dtype=np.uint64)

    def reset(self, cars: np.ndarray) -> None:
        self._readings[cars] = 0

    def read(
        self, grid: FloatArray, times: FloatArray, keys: FloatArray, cars: np.ndarray | slice
    ) -> FloatArray:
        """(k, corners * points): the readings of ``cars`` (their rows of the batch's road
        ``grid`` and sensor ``keys``) at their times ``times`` (k,) [s], corner by corner."""
        spec = self.spec
        ahead = np.asarray(times, dtype=float)[:, None, None] + spec.times
        x = self.speed * ahead - self.behind[:, None]  # (k, corners, points) [m]
        u = np.maximum(x, 0.0) / self.dx
        k = np.floor(u).astype(np.int64)
        outside = k + 1 >= grid.shape[3]  # past the grid: NaN, as the core's track_at
        k[outside] = 0
        car = np.arange(grid.shape[0])[cars][:, None, None]
        track = self.tracks[:, None]
        z0, z1 = grid[car, track, ELEVATION, k], grid[car, track, ELEVATION, k + 1]
        s0, s1 = grid[car, track, SLOPE, k], grid[car, track, SLOPE, k + 1]
        elevation, _ = hermite.py_func(u - k, z0, z1, s0, s1, self.dx)
        elevation[outside] = np.nan
        elevation = np.where(x < 0.0, 0.0, elevation).reshape(len(elevation), -1)  # level before
        if spec.noise == 0.0:
            return elevation
        count = self._readings[cars]
        width = np.uint64(elevation.shape[1])
        pairs = NOISE_STREAM + count[:, None] * width + np.arange(width, dtype=np.uint64)
        self._readings[cars] += np.uint64(1)
        return elevation + spec.noise * normal_pairs(keys[:, None], pairs)[0]
