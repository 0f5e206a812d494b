"""The swarm's terrain penalty: how far sampled paths leave the height band.

The paper's PSO variants know no ground. With terrain their cost (:class:`uavplan.planning.cost.
SwarmCost`) adds, per sample, how far (m) it is below the band's floor or above its
ceiling, divided by :data:`DEPTH_SCALE`, at the same weight as a zone's depth. The band is
laid out once on a plan-view raster over the bounds (cells of :data:`CELL` m): the floor of
a cell is min_agl above the highest ground the cell's footprint touches, its ceiling
max_agl above the lowest (the conservative envelope, :mod:`uavplan.world.terrain`), both
as local z; unknown ground has its floor above the bounds, so every sample there pays.
This only steers the swarm: feasibility is the exact leg check
(:meth:`uavplan.world.terrain_scene.TerrainSetting.judge`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CELL = 20.0  # m, the raster's cell side (at most; fewer than MAX_CELLS a side)
MAX_CELLS = 400  # cells along a side at most
DEPTH_SCALE = 10.0  # m below the floor (or above the ceiling) that count as one unit


@dataclass(frozen=True, eq=False)
class TerrainPenalty:
    """Floor and ceiling (ny, nx) local z m over cells from ``corner`` (x, y) of ``side`` m."""

    floor: np.ndarray
    ceiling: np.ndarray
    corner: np.ndarray
    side: float

    @classmethod
    def of(cls, scenario) -> TerrainPenalty:
        setting = scenario.terrain
        model = setting.model
        bmin, bmax = scenario.bounds_min, scenario.bounds_max
        span = bmax[:2] - bmin[:2]
        side = float(max(CELL, span.max() / MAX_CELLS))
        nx, ny = (np.ceil(span / side).astype(int) + 1)
        x = bmin[0] + (np.arange(nx) + 0.5) * side - side / 2
        y = bmin[1] + (np.arange(ny) + 0.5) * side - side / 2
        grid = np.array(np.meshgrid(x, y)).reshape(2, -1).T
        mid = 0.5 * (bmin[2] + bmax[2])
        centre = np.column_stack([grid, np.full(len(grid), mid)])
        high, low = model.envelope(centre, centre, side / np.sqrt(2) + scenario.clearance)
        top = float(bmax[2]) + 100.0
        floor = model.local_z(grid, high + setting.min_agl)
        floor = np.where(np.isnan(floor), top, floor)
        if setting.max_agl is None:
            ceiling = np.full(len(grid), np.inf)
        else:
            ceiling = model.local_z(grid, low + setting.max_agl)
            ceiling = np.where(np.isnan(ceiling), -np.inf, ceiling)
        return cls(floor.reshape(ny, nx), ceiling.reshape(ny, nx),
                   np.array([x[0] - side / 2, y[0] - side / 2]), side)

    def __call__(self, xyz: np.ndarray) -> np.ndarray:
        """Penalty units (N,) of samples ``xyz`` (3, N) local ENU m."""
        ny, nx = self.floor.shape
        col = np.clip(((xyz[0] - self.corner[0]) / self.side).astype(int), 0, nx - 1)
        row = np.clip(((xyz[1] - self.corner[1]) / self.side).astype(int), 0, ny - 1)
        below = np.maximum(self.floor[row, col] - xyz[2], 0.0)
        above = np.maximum(xyz[2] - self.ceiling[row, col], 0.0)
        return np.minimum(below + above, 1e6) / DEPTH_SCALE
