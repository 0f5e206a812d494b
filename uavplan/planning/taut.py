"""Pulling a feasible route taut against the exact zones.

The global routes of :mod:`uavplan.planning.auto` keep out of discs that hold the zones (for a
prism a covering circle, for a profile route the band of altitudes it may fly at), so
next to a prism or over a low zone they keep more room than the clearance needs.
:func:`tighten` takes that room back, judging every leg with the exact 3D distance to
every zone (:meth:`uavplan.world.zones.Zones.clearance`):

1. **shortcut** — from each kept vertex, a far later vertex whose chord clears every
   zone by ``need`` m, found by doubling then bisecting the step (first and last);
2. **rounds** of: a middle vertex on every leg longer than :data:`SPLIT` m, so the
   route can bend where it needs to; then twice for each half of the interior
   vertices (every other one): **pull** each toward the nearest point of the chord
   between its neighbours, by the largest of 1, 1/2, ..., 1/2^:data:`HALVINGS` of the
   way that keeps both its legs clear, and **slide** it by the best of a few axis
   steps that shortens its legs and keeps them clear (a vertex held by a zone moves
   along it). Rounds stop when one gains less than :data:`GAIN`;
3. **settle** — when the rounds gained, SLSQP on the vertices (:func:`_settle`).

No step makes the route longer (|a - p| + |p - b| is convex in p and smallest on the
chord; a slide is taken only when it shortens) or lets a leg come closer than ``need``
to a zone or leave the bounds. All lengths
are metres in the scenario's local ENU frame.
"""

from __future__ import annotations

import numpy as np

ROUNDS = 8  # split, pull and slide rounds at most
HALVINGS = 6  # a vertex moves by 1, 1/2, ... 1/64 of the way to its neighbours' chord
SPLIT = 50.0  # m: legs longer than this get a middle vertex before each pull
GAIN = 1e-4  # relative: stop when a round shortens the route by less than this
SLACK = 1e-9  # m kept above ``need``: the final judge sums the same distances differently


def tighten(points: np.ndarray, zones, need: float, low: np.ndarray,
            high: np.ndarray) -> np.ndarray:
    """The polyline ``points`` (n, 3), clear of ``zones`` by ``need`` m and inside the box
    ``low``-``high``, made shorter and still so: same ends, every leg judged exactly.
    The work is bounded by counts (rounds, vertices, iterations), never by time, so the
    result does not depend on the machine."""
    zones = _near(points, zones, need)
    need = need + SLACK
    path = _shortcut(points, zones, need)
    length = first = _length(path)
    for _ in range(ROUNDS):
        path = _split(path)
        for parity in (1, 2, 1, 2):
            path = _pull(path, zones, need, parity)
            path = _slide(path, zones, need, parity, low, high)
        shorter = _length(path)
        if shorter > length * (1.0 - GAIN):
            break
        length = shorter
    path = _shortcut(path, zones, need)
    if length > first * (1.0 - GAIN):
        return path  # already taut (a route around spheres): no SLSQP
    return _settle(path, zones, need, low, high)


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def _near(points: np.ndarray, zones, need: float):
    """The zones whose boxes come within ``need`` (plan view) of the convex hull of
    ``points``: every route this module makes lies in that hull. The boxes near the
    points' bounding box are found first; the hull (shapely) refines them only when more
    than :data:`HULL_ZONES` remain, so small scenes do not import shapely."""
    if zones.count == 0:
        return zones
    low, high = zones.boxes()
    reach = need + 1e-6
    near = np.all((high[:, :2] >= points[:, :2].min(axis=0) - reach)
                  & (low[:, :2] <= points[:, :2].max(axis=0) + reach), axis=1)
    if np.count_nonzero(near) <= HULL_ZONES:
        return zones.take(near)
    import shapely

    hull = shapely.convex_hull(shapely.multipoints(points[:, :2]))
    rows = np.flatnonzero(near)
    boxes = shapely.box(low[rows, 0], low[rows, 1], high[rows, 0], high[rows, 1])
    near[rows] = shapely.distance(boxes, hull) <= reach
    return zones.take(near)


HULL_ZONES = 64  # zones near the bounding box above which the convex hull sorts them


def _clear(zones, a: np.ndarray, b: np.ndarray, need: float) -> np.ndarray:
    """Whether each segment a->b (N, 3) clears every zone by ``need``."""
    if zones.count == 0 or len(a) == 0:
        return np.ones(len(a), bool)
    return zones.clearance(a, b).min(axis=1) >= need


def _shortcut(path: np.ndarray, zones, need: float) -> np.ndarray:
    """Each kept vertex joined to a far later vertex whose chord is clear: the reach
    doubles while the chord stays clear, then bisects back to the last clear one."""
    kept = [0]
    last = len(path) - 1

    def clear(i: int, j: int) -> bool:
        return bool(_clear(zones, path[i:i + 1], path[j:j + 1], need)[0])

    while kept[-1] < last:
        i = kept[-1]
        good, step, bad = i + 1, 1, None  # a leg of the route: clear
        while good < last:
            probe = min(good + step, last)
            if not clear(i, probe):
                bad = probe
                break
            good, step = probe, step * 2
        while bad is not None and bad - good > 1:
            middle = (good + bad) // 2
            good, bad = (middle, bad) if clear(i, middle) else (good, middle)
        kept.append(good)
    return path[kept]


def _split(path: np.ndarray) -> np.ndarray:
    """A middle vertex on every leg longer than :data:`SPLIT`."""
    long = np.linalg.norm(np.diff(path, axis=0), axis=1) > SPLIT
    middles = 0.5 * (path[:-1][long] + path[1:][long])
    where = np.flatnonzero(long) + 1
    return np.insert(path, where, middles, axis=0)


def _pull(path: np.ndarray, zones, need: float, first: int) -> np.ndarray:
    """Interior vertices ``first``, ``first + 2``, ... moved toward their neighbours'
    chord as far as both their legs stay clear."""
    at = np.arange(first, len(path) - 1, 2)
    if len(at) == 0:
        return path
    a, v, b = path[at - 1], path[at], path[at + 1]
    chord = b - a
    t = np.clip(np.einsum("ij,ij->i", v - a, chord)
                / np.maximum(np.einsum("ij,ij->i", chord, chord), 1e-300), 0.0, 1.0)
    target = a + t[:, None] * chord
    moved = path.copy()
    pending = np.ones(len(at), bool)
    for k in range(HALVINGS + 1):
        if not pending.any():
            break
        rows = np.flatnonzero(pending)
        p = v[rows] + 0.5**k * (target[rows] - v[rows])
        ok = _clear(zones, a[rows], p, need) & _clear(zones, p, b[rows], need)
        moved[at[rows[ok]]] = p[ok]
        pending[rows[ok]] = False
    return moved


def _slide(path: np.ndarray, zones, need: float, first: int, low: np.ndarray,
           high: np.ndarray) -> np.ndarray:
    """Interior vertices ``first``, ``first + 2``, ... each moved by the largest of
    :data:`SLIDE_STEPS` (of its shorter leg) that, in the way that shortens its legs
    most at that step among the six axis directions and both ways along its two legs,
    keeps them clear and stays in the box: a vertex held by a zone slides along it
    (along a leg, that leg keeps its line)."""
    at = np.arange(first, len(path) - 1, 2)
    if len(at) == 0:
        return path
    a, v, b = path[at - 1], path[at], path[at + 1]
    back, ahead = np.linalg.norm(v - a, axis=1), np.linalg.norm(b - v, axis=1)
    along = np.stack([(v - a) / np.maximum(back, 1e-300)[:, None],
                      (b - v) / np.maximum(ahead, 1e-300)[:, None]], axis=1)
    ways = np.concatenate([np.broadcast_to(_AXES, (len(at), 6, 3)), along, -along], axis=1)
    steps = (np.minimum(back, ahead)[:, None, None, None] * SLIDE_STEPS[None, :, None, None]
             * ways[:, None])
    p = v[:, None, None] + steps  # (V, steps, ways, 3)
    gain = (back + ahead)[:, None, None] - (np.linalg.norm(p - a[:, None, None], axis=3)
                                           + np.linalg.norm(b[:, None, None] - p, axis=3))
    gain = np.where(np.all((p >= low) & (p <= high), axis=3), gain, -np.inf)
    best = gain.argmax(axis=2)  # per vertex and step size, the way that gains most
    moved = path.copy()
    pending = np.ones(len(at), bool)
    for k in range(len(SLIDE_STEPS)):  # largest step first
        rows = np.flatnonzero(pending)
        rows = rows[gain[rows, k, best[rows, k]] > 1e-9]
        if len(rows) == 0:
            continue
        q = p[rows, k, best[rows, k]]
        ok = _clear(zones, a[rows], q, need) & _clear(zones, q, b[rows], need)
        moved[at[rows[ok]]] = q[ok]
        pending[rows[ok]] = False
    return moved


SLIDE_STEPS = np.array([0.25, 0.05, 0.01, 0.002])  # of the shorter leg, per slide
_AXES = np.vstack([np.eye(3), -np.eye(3)])


def _settle(path: np.ndarray, zones, need: float, low: np.ndarray,
            high: np.ndarray) -> np.ndarray:
    """The interior vertices moved by SLSQP (:func:`scipy.optimize.minimize`) to
    minimise the length subject to every leg's exact clearance >= ``need`` and the box;
    the leg clearances' Jacobian by forward differences, all vertices at once (a leg
    has one vertex of each parity). Kept only when every leg then clears and the route
    is shorter."""
    inner = len(path) - 2
    if inner < 1 or inner > SETTLE_VERTICES or zones.count == 0:
        return path
    from scipy.optimize import minimize

    ends = path[[0, -1]]

    def full(x: np.ndarray) -> np.ndarray:
        return np.vstack([ends[:1], x.reshape(-1, 3), ends[1:]])

    def legs(p: np.ndarray) -> np.ndarray:
        return zones.clearance(p[:-1], p[1:]).min(axis=1)

    def length(x: np.ndarray) -> tuple[float, np.ndarray]:
        p = full(x)
        step = np.diff(p, axis=0)
        norm = np.maximum(np.linalg.norm(step, axis=1), 1e-12)
        unit = step / norm[:, None]
        return float(norm.sum()), (unit[:-1] - unit[1:]).ravel()

    def jacobian(x: np.ndarray) -> np.ndarray:
        p = full(x)
        base = legs(p)
        out = np.zeros((len(base), inner, 3))
        for parity in (0, 1):
            mine = np.arange(parity, inner, 2)
            for axis in range(3):
                q = p.copy()
                q[mine + 1, axis] += _EPS
                change = (legs(q) - base) / _EPS
                out[mine, mine, axis] = change[mine]  # leg k's start vertex is k
                out[mine + 1, mine, axis] = change[mine + 1]  # leg k + 1's end vertex is k
        return out.reshape(len(base), -1)

    x0 = path[1:-1].ravel()
    box = list(zip(np.tile(low, inner), np.tile(high, inner), strict=True))
    found = minimize(length, x0, jac=True, method="SLSQP", bounds=box,
                     constraints=[{"type": "ineq",
                                   "fun": lambda x: legs(full(x)) - need - _SETTLE_SLACK,
                                   "jac": jacobian}],
                     options={"maxiter": SETTLE_ITERATIONS, "ftol": 1e-9})
    p = full(np.clip(found.x, np.tile(low, inner), np.tile(high, inner)))
    if legs(p).min() >= need and _length(p) < _length(path):
        return p
    return path


SETTLE_VERTICES = 30  # routes with more interior vertices are not settled
SETTLE_ITERATIONS = 30
_EPS = 1e-6  # m, the finite-difference step
_SETTLE_SLACK = 1e-5  # m asked beyond ``need``: SLSQP meets constraints to a tolerance
