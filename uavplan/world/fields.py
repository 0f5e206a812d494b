"""Limits and readers of the fields a scenario and a zone file share (local ENU metres).

Kept apart from :mod:`uavplan.world.scenario` so that the zone-file readers
(:mod:`uavplan.world.zonefiles`), which the scenario calls, need not import it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.jsonfields import FieldReader, kind

MAX_COORDINATE = 1e6  # m: |x|, |y|, |z| of bounds, start, goal and NFZ centres (1000 km)
MAX_LENGTH = 1e6  # m: NFZ radius and clearance
MAX_ZONE_NAME = 200  # characters of a zone's name
MAX_POLYGON_VERTICES = 2_000  # per prism (the simplicity test compares every edge pair)


def vector(v: FieldReader, value: Any, where: str, count: int) -> np.ndarray:
    """``count`` finite numbers (m) within :data:`MAX_COORDINATE` of 0, naming ``where``."""
    xyz = np.array(v.numbers(value, where, count, finite=True))
    for axis, x in enumerate(xyz):
        if abs(x) > MAX_COORDINATE:
            v.fail(f"{where}[{axis}]", f"{x:g} m is outside [-{MAX_COORDINATE:g},"
                   f" {MAX_COORDINATE:g}] m")
    return xyz


def polygon(v: FieldReader, value: Any, where: str) -> np.ndarray:
    """A simple polygon's vertices (n, 2), counter-clockwise, not closed.

    Accepts either orientation and a closing vertex equal to the first; repeated
    consecutive vertices are merged. Fewer than 3 vertices, zero area and
    self-intersection fail, naming ``where``.
    """
    if not isinstance(value, list):
        v.fail(where, f"expected a list of [x, y] vertices, got {kind(value)}")
    if len(value) > MAX_POLYGON_VERTICES + 1:
        v.fail(where, f"{len(value)} vertices, more than the largest accepted,"
               f" {MAX_POLYGON_VERTICES:,}")
    points = np.array([vector(v, p, f"{where}[{k}]", 2) for k, p in enumerate(value)]
                      ).reshape(-1, 2)
    if len(points):
        keep = np.ones(len(points), bool)
        keep[1:] = np.any(points[1:] != points[:-1], axis=1)
        points = points[keep]
    if len(points) > 1 and np.all(points[0] == points[-1]):
        points = points[:-1]
    if len(points) < 3:
        v.fail(where, f"a polygon needs at least 3 distinct vertices (got {len(points)})")
    nxt = np.roll(points, -1, axis=0)
    area = 0.5 * float(np.sum(points[:, 0] * nxt[:, 1] - nxt[:, 0] * points[:, 1]))
    crossing = _self_intersection(points)
    if crossing is not None:
        j, k = crossing
        v.fail(where, f"the polygon intersects itself (edge {j} meets edge {k}):"
               " a zone must be a simple polygon")
    if area == 0.0:
        v.fail(where, "the polygon has no area (its vertices are collinear)")
    return points if area > 0 else points[::-1].copy()


def _self_intersection(points: np.ndarray) -> tuple[int, int] | None:
    """The first pair of non-adjacent edges that meet (touching counts), or None."""
    n = len(points)
    a, b = points, np.roll(points, -1, axis=0)
    j, k = np.triu_indices(n, 1)
    adjacent = (k == j + 1) | ((j == 0) & (k == n - 1))
    j, k = j[~adjacent], k[~adjacent]

    def orient(p, q, r):
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1])
                       - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    def on(p, q, r):  # r collinear with p-q: within its box
        low, high = np.minimum(p, q), np.maximum(p, q)
        return np.all((low <= r) & (r <= high), axis=1)

    for first in range(0, len(j), 1 << 20):
        jj, kk = j[first:first + (1 << 20)], k[first:first + (1 << 20)]
        p1, q1, p2, q2 = a[jj], b[jj], a[kk], b[kk]
        o1, o2, o3, o4 = orient(p1, q1, p2), orient(p1, q1, q2), orient(p2, q2, p1), \
            orient(p2, q2, q1)
        meet = (o1 * o2 < 0) & (o3 * o4 < 0)
        meet |= (o1 == 0) & on(p1, q1, p2)
        meet |= (o2 == 0) & on(p1, q1, q2)
        meet |= (o3 == 0) & on(p2, q2, p1)
        meet |= (o4 == 0) & on(p2, q2, q1)
        hit = np.flatnonzero(meet)
        if len(hit):
            return int(jj[hit[0]]), int(kk[hit[0]])
    return None
