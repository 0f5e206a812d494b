"""A 3D lattice route: the auto pipeline's fallback when no plane through start and goal
holds a route (:mod:`uavplan.planning.auto`).

Nodes are the points of a regular grid over the bounds (about :data:`NODES` of them)
outside every zone inflated by the clearance + margin, plus start and goal; edges join
the 26 neighbours of each node (and start and goal to the nodes within two cells)
when the straight segment clears every inflated zone (exact segment distances, tested
only where an end is within a cell diagonal of a zone: elsewhere it cannot touch one).
Dijkstra (:func:`scipy.sparse.csgraph.dijkstra`) finds the shortest lattice path, which
is then pulled taut (each vertex joined to the farthest later one it sees).
Without a path, the sizes of the free regions start and goal reach tell whether the
start or the goal is boxed in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cost import segment_squared_distances

NODES = 30_000  # grid points over the bounds, about


@dataclass(frozen=True)
class LatticeRoute:
    points: np.ndarray | None  # (n, 3) taut polyline, None when the lattice holds no path
    spacing: float  # m, the grid's cell
    reason: str  # why there is no path, when there is none


def lattice_route(scenario, inflate: float, nodes: int = NODES) -> LatticeRoute:
    """Shortest path on the lattice keeping clearance + ``inflate`` from every zone."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    low, high = scenario.bounds_min.astype(float), scenario.bounds_max.astype(float)
    extent = np.maximum(high - low, 0.0)
    live = extent > 0
    volume = float(np.prod(extent[live]))
    h = (volume / nodes) ** (1.0 / max(int(live.sum()), 1))
    counts = np.where(live, np.maximum(np.ceil(extent / h).astype(int) + 1, 2), 1)
    axes = [np.linspace(low[k], high[k], counts[k]) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    centers = scenario.nfz_centers
    reach = scenario.nfz_radii + scenario.clearance + inflate
    cell = float(np.sqrt(((extent / np.maximum(counts - 1, 1)) ** 2).sum()))
    gap = _gaps(grid, centers, reach)
    free = gap > 0
    near = gap < cell
    index = -np.ones(len(grid), dtype=np.intp)
    index[free] = np.arange(int(free.sum()))
    points = np.vstack([grid[free], scenario.start, scenario.goal]).astype(float)
    near = np.concatenate([near[free], [True, True]])
    n = len(points)
    start, goal = n - 2, n - 1
    shape = tuple(int(c) for c in counts)
    ids = index.reshape(shape)
    a_list, b_list = [], []
    for offset in _forward_offsets():
        src = ids[tuple(slice(max(0, -o), s - max(0, o)) for o, s in zip(offset, shape,
                                                                           strict=True))]
        dst = ids[tuple(slice(max(0, o), s - max(0, -o)) for o, s in zip(offset, shape,
                                                                          strict=True))]
        ok = (src >= 0) & (dst >= 0)
        a_list.append(src[ok])
        b_list.append(dst[ok])
    for end in (start, goal):  # start and goal to the free nodes within two cells
        close = np.flatnonzero(np.linalg.norm(points[:-2] - points[end], axis=1) <= 2 * cell)
        a_list.append(np.full(len(close), end))
        b_list.append(close)
    a = np.concatenate(a_list)
    b = np.concatenate(b_list)
    check = near[a] | near[b]
    keep = np.ones(len(a), bool)
    keep[check] = _clear(points[a[check]], points[b[check]], centers, reach)
    a, b = a[keep], b[keep]
    weight = np.maximum(np.linalg.norm(points[b] - points[a], axis=1), 1e-12)
    graph = coo_matrix((weight, (a, b)), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=start, return_predecessors=True)
    if not np.isfinite(dist[goal]):
        from_goal = dijkstra(graph, directed=False, indices=goal, limit=np.inf)
        return LatticeRoute(None, cell, _why(np.isfinite(dist).sum(),
                                             np.isfinite(from_goal).sum(), n, cell))
    chain = [goal]
    while chain[-1] != start:
        chain.append(int(pred[chain[-1]]))
    path = points[chain[::-1]]
    return LatticeRoute(_taut(path, centers, reach), cell, "")


def _why(from_start: int, from_goal: int, free: int, cell: float) -> str:
    if from_start < 0.1 * free <= from_goal:
        where = "the start is boxed in"
    elif from_goal < 0.1 * free <= from_start:
        where = "the goal is boxed in (e.g. unreachable under the zones below the ceiling)"
    else:
        where = "start and goal lie in separate free regions"
    return (f"no feasible path found: {where} (a {cell:.2g} m lattice search reached"
            f" {from_start - 1} of {free - 2} free points from the start,"
            f" {from_goal - 1} from the goal)")


def _forward_offsets() -> list[tuple[int, int, int]]:
    out = []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                if (dx, dy, dz) > (0, 0, 0):
                    out.append((dx, dy, dz))
    return out


def _gaps(points, centers, reach) -> np.ndarray:
    """Distance (N,) from each point to the nearest inflated zone surface (inf if none)."""
    out = np.full(len(points), np.inf)
    if len(reach) == 0:
        return out
    rows = max(1, (1 << 21) // len(reach))
    for first in range(0, len(points), rows):
        part = points[first:first + rows]
        d = np.sqrt(((part[:, None, :] - centers[None, :, :]) ** 2).sum(axis=2)) - reach
        out[first:first + rows] = d.min(axis=1)
    return out


def _clear(a, b, centers, reach) -> np.ndarray:
    """Whether each segment a->b (E, 3) clears every inflated zone."""
    if len(reach) == 0 or len(a) == 0:
        return np.ones(len(a), bool)
    out = np.empty(len(a), bool)
    rows = max(1, (1 << 20) // len(reach))
    for first in range(0, len(a), rows):
        d2 = segment_squared_distances(a[first:first + rows], b[first:first + rows], centers)
        out[first:first + rows] = np.all(d2 > reach**2, axis=1)
    return out


def _taut(path, centers, reach) -> np.ndarray:
    """The lattice path pulled taut: from each kept vertex to the farthest one it sees."""
    kept = [0]
    while kept[-1] < len(path) - 1:
        i = kept[-1]
        later = np.arange(i + 1, len(path))
        ok = _clear(np.repeat(path[i:i + 1], len(later), axis=0), path[later], centers, reach)
        blocked = np.flatnonzero(~ok)
        last = later[-1] if len(blocked) == 0 else later[max(blocked[0] - 1, 0)]
        kept.append(int(max(last, i + 1)))
    return path[kept]

