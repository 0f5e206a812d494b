"""A fine-grid reference for terrain plans: the shortest path over a lattice of plan-view
columns and height levels that keeps the band, by Dijkstra (scipy.sparse.csgraph).

Columns are ``spacing`` m apart in a corridor about the start-goal line; a column's band is
[highest ground + min_agl, lowest ground + max_agl] over its cell (the same conservative
envelope the planner judges, :meth:`uavplan.world.terrain.Terrain.envelope`), inside the
bounds; levels are ``dz`` m apart. Moves go to the 16 neighbours (the 8 nearest and the
8 knight moves: at most 2.7 % longer than straight in plan view) climbing or descending
up to ``climb`` levels; a move is kept when its heights at a quarter, half and three
quarters of the way are inside the bands of the columns there. Start and goal join every
level of their column by the vertical climb (descent). Used by scripts/bench_speed.py.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

MOVES = [(1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
         (2, 1), (1, 2), (-1, 2), (-2, 1), (-2, -1), (-1, -2), (1, -2), (2, -1)]


def grid_length(scenario, spacing: float, dz: float, half_width: float, climb: int = 4
                ) -> float:
    """The reference's shortest length (m), inf without a path."""
    setting = scenario.terrain
    model = setting.model
    start, goal = scenario.start[:2], scenario.goal[:2]
    along = goal - start
    length = float(np.hypot(*along))
    unit = along / length
    normal = np.array([-unit[1], unit[0]])
    u = np.arange(-2, int(np.ceil(length / spacing)) + 3) * spacing
    v = np.arange(-int(half_width / spacing), int(half_width / spacing) + 1) * spacing
    uu, vv = np.meshgrid(u, v, indexing="ij")
    xy = start + uu[..., None] * unit + vv[..., None] * normal
    flat = xy.reshape(-1, 2)
    mid = 0.5 * (scenario.bounds_min[2] + scenario.bounds_max[2])
    centre = np.column_stack([flat, np.full(len(flat), mid)])
    high, low = model.envelope(centre, centre, spacing / np.sqrt(2) + scenario.clearance)
    floor = np.maximum(high + setting.min_agl, model.amsl(
        np.column_stack([flat, np.full(len(flat), scenario.bounds_min[2])])))
    ceiling = model.amsl(np.column_stack([flat, np.full(len(flat), scenario.bounds_max[2])]))
    if setting.max_agl is not None:
        ceiling = np.minimum(ceiling, low + setting.max_agl)
    floor = np.where(np.isnan(floor), np.inf, floor).reshape(uu.shape)
    ceiling = np.where(np.isnan(ceiling), -np.inf, ceiling).reshape(uu.shape)
    ok_columns = floor <= ceiling
    base = float(np.min(floor[ok_columns]))
    levels = base + dz * np.arange(int(np.ceil((np.max(ceiling[ok_columns]) - base) / dz)) + 1)
    ni, nj, nk = len(u), len(v), len(levels)
    inside = (levels[None, None] >= floor[..., None]) & (levels[None, None] <= ceiling[..., None])
    index = np.arange(ni * nj * nk).reshape(ni, nj, nk)
    rows, cols, weights = [], [], []
    i, j, k = np.nonzero(inside)
    for di, dj in MOVES:
        for dk in range(-climb, climb + 1):
            ti, tj, tk = i + di, j + dj, k + dk
            ok = (ti >= 0) & (ti < ni) & (tj >= 0) & (tj < nj) & (tk >= 0) & (tk < nk)
            ok[ok] = inside[ti[ok], tj[ok], tk[ok]]
            for f in (0.25, 0.5, 0.75):
                mi = np.clip(np.rint(i + f * di).astype(int), 0, ni - 1)
                mj = np.clip(np.rint(j + f * dj).astype(int), 0, nj - 1)
                h = levels[k] + f * dk * dz
                ok &= (h >= floor[mi, mj]) & (h <= ceiling[mi, mj])
            rows.append(index[i[ok], j[ok], k[ok]])
            cols.append(index[ti[ok], tj[ok], tk[ok]])
            weights.append(np.full(int(ok.sum()), np.hypot(spacing * np.hypot(di, dj), dk * dz)))
    source, sink = ni * nj * nk, ni * nj * nk + 1
    heights = model.amsl(np.vstack([scenario.start, scenario.goal]))
    i0, i1 = 2, 2 + int(round(length / spacing))
    j0 = nj // 2
    for column, node, h in ((i0, source, heights[0]), (i1, sink, heights[1])):
        ks = np.flatnonzero(inside[column, j0])
        if node == source:
            rows.append(np.full(len(ks), node))
            cols.append(index[column, j0, ks])
        else:
            rows.append(index[column, j0, ks])
            cols.append(np.full(len(ks), node))
        weights.append(np.abs(levels[ks] - h) + 1e-9)
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(sink + 1, sink + 1)).tocsr()
    gap = float(i1 - i0) * spacing - length  # the goal column is rounded onto the grid
    return float(dijkstra(graph, indices=source)[sink]) - gap
