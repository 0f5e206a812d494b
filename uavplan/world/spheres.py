"""Spherical no-fly zones (the paper's zones) and the closed-form segment distances to them.

All lengths are metres in the scenario's local ENU frame. :func:`segment_squared_distances`
is exact and robust at any offset from the origin; :func:`spheres_clearance` prunes a
polyline's segments by blocks and stays exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_PAIR_CHUNK = 1 << 20  # segment-zone pairs per block of the sphere distances
BLOCK = 64  # polyline segments per box prune
RING = 72  # vertices of a circle's outline (GeoJSON, plot)


def segment_squared_distances(a: np.ndarray, b: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Squared distances (N, n), m^2, from centres (n, 3) to segments a->b (N, 3 each).

    Numerically robust at any offset from the origin: the nearest point's offset
    ``(c - a) - t (b - a)`` is formed per axis before squaring, so the error is a
    few ulps of the distance and the segment length (1e-11 m at 100 km), not of
    the coordinates squared. Only the parameter ``t`` (clamped to [0, 1]) comes
    from a matrix product; an error in ``t`` moves the nearest point along the
    segment, where the distance is stationary. Works for any dimension (2D too).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    centers = np.asarray(centers, dtype=float)
    n_seg, n_zone = len(a), len(centers)
    out = np.empty((n_seg, n_zone))
    if n_seg == 0 or n_zone == 0:
        return out
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    inverse = np.divide(1.0, dd, out=np.zeros_like(dd), where=dd > 0.0)  # a point: t = 0
    rows = max(1, _PAIR_CHUNK // n_zone)
    for first in range(0, n_seg, rows):
        part = slice(first, first + rows)
        t = centers @ d[part].T  # (n, k): c . d
        t = t.T - np.einsum("ij,ij->i", a[part], d[part])[:, None]  # (k, n): (c - a) . d
        t *= inverse[part, None]
        np.clip(t, 0.0, 1.0, out=t)
        total = out[part]
        for axis in range(a.shape[1]):
            offset = centers[None, :, axis] - a[part, axis, None]
            offset -= t * d[part, axis, None]
            offset *= offset
            if axis == 0:
                total[...] = offset
            else:
                total += offset
    return out


def surface_clearance(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> float:
    """Smallest distance (m) from ``points`` (N, 3) to any sphere surface; inf if none.

    Negative when a point is inside a sphere.
    """
    if len(radii) == 0:
        return float("inf")
    best = np.inf
    for chunk in np.array_split(points, max(1, len(points) * len(radii) // 500_000)):
        diff = chunk[:, None, :] - centers[None, :, :]
        best = min(best, float((np.sqrt((diff**2).sum(axis=2)) - radii).min()))
    return best


def spheres_clearance(points: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                       near: float = 1.0) -> float:
    """Smallest distance (m) from the polyline ``points`` (n, 3) to any sphere surface.

    Exact segment distances (negative inside a sphere), inf without spheres. Blocks
    of :data:`BLOCK` segments are tested only against the spheres that come within
    the current bound of their bounding box; the bound starts at ``near`` m and
    grows only while no sphere is that close, so the result is exact.
    """
    points = np.asarray(points, dtype=float)
    if len(radii) == 0:
        return float("inf")
    if len(points) == 1:
        points = np.vstack([points, points])
    starts = np.arange(0, len(points) - 1, BLOCK)
    low = np.array([points[i : i + BLOCK + 1].min(axis=0) for i in starts])
    high = np.array([points[i : i + BLOCK + 1].max(axis=0) for i in starts])
    bound = max(near, 1e-3)
    while True:
        best = math.inf
        for i, lo, hi in zip(starts, low, high, strict=True):
            gap = np.maximum(lo - centers, 0.0) + np.maximum(centers - hi, 0.0)
            close = np.flatnonzero(np.sqrt(np.einsum("ij,ij->i", gap, gap)) - radii
                                   < min(best, bound))
            if len(close) == 0:
                continue
            block = points[i : i + BLOCK + 1]
            dist = np.sqrt(segment_squared_distances(block[:-1], block[1:], centers[close]))
            best = min(best, float((dist - radii[close]).min()))
        if best < bound:
            return best
        bound *= 8.0  # nothing that close: every sphere was at least ``bound`` away


def circle_outline(center, radius: float) -> np.ndarray:
    """A circle's outline: :data:`RING` x-y vertices (m) about ``center``."""
    angles = np.linspace(0.0, 2.0 * np.pi, RING, endpoint=False)
    return np.asarray(center, float)[:2] + radius * np.column_stack([np.cos(angles),
                                                                    np.sin(angles)])


@dataclass(frozen=True, eq=False)
class Spheres:
    """Spheres: centres (k, 3), radii (k,); ``index`` their places in the scenario."""

    index: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    kind = "sphere"

    @classmethod
    def empty(cls) -> Spheres:
        return cls(np.zeros(0, np.intp), np.zeros((0, 3)), np.zeros(0))

    def take(self, keep: np.ndarray) -> Spheres:
        return Spheres(self.index[keep], self.centers[keep], self.radii[keep])

    def clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Signed clearance (N, k) of segments a->b to the spheres' surfaces."""
        return np.sqrt(segment_squared_distances(a, b, self.centers)) - self.radii

    def pair_clearance(self, a, b, zone) -> np.ndarray:
        """Signed clearance (P,) of segment a[p]->b[p] to sphere zone[p]."""
        d = b - a
        dd = (d * d).sum(axis=1)
        to = self.centers[zone] - a
        t = np.clip(np.divide((to * d).sum(axis=1), dd, out=np.zeros(len(dd)), where=dd > 0),
                    0.0, 1.0)
        to -= t[:, None] * d
        return np.sqrt((to * to).sum(axis=1)) - self.radii[zone]

    def footprint_gap(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Plan-view clearance (N, k) of segments a->b to the widest section (disc)."""
        return np.sqrt(segment_squared_distances(a[:, :2], b[:, :2], self.centers[:, :2])) \
            - self.radii

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned boxes (k, 3) low and high that hold the solids."""
        r = self.radii[:, None]
        return self.centers - r, self.centers + r

    def outlines(self) -> list[np.ndarray]:
        return [circle_outline(c[:2], r) for c, r in zip(self.centers, self.radii, strict=True)]

    def limits(self) -> np.ndarray:
        """(k, 2) lowest and highest z of each solid."""
        return np.column_stack([self.centers[:, 2] - self.radii, self.centers[:, 2] + self.radii])

    def to_dicts(self) -> list[dict]:
        return [{"center": c.tolist(), "radius": float(r)}
                for c, r in zip(self.centers, self.radii, strict=True)]
