"""Zones in plan view: the discs a band of altitudes sees, for the exact route search.

A route that flies at altitudes within a band ``[low, high]`` (m, local ENU z) over a
place keeps ``clearance`` from a zone if its plan-view track keeps out of that zone's
disc for the band:

* a **vertical column** (a cylinder; centre, radius r, floor f, ceiling g) is seen as
  the disc of radius ``r + sqrt(c^2 - dz^2)``, where ``dz`` is the height gap between
  the band and ``[f, g]`` (0 when they overlap) and ``c`` the clearance; not at all
  when ``dz >= c``. Exact: the 3D distance from a point to a column is
  ``hypot(plan-view distance - r, height gap)``.
* a **sphere** (centre z, radius R) as the disc ``sqrt((R + c)^2 - dz^2)`` about its
  centre, ``dz`` the gap between the band and the centre's height (exact).
* a **prism** of at most :data:`EXACT_VERTICES` vertices by its own polygon, kept
  ``r + sqrt(c^2 - dz^2)`` from (r = 0) — exact — with a column of radius 0 at each
  vertex, where a shortest track bends around it (:class:`uavplan.planning.exact.Polygons`);
* a larger **prism** is covered by columns (conservative): its polygon by the smallest
  enclosing circle, or, when the polygon is elongated, by the smallest enclosing
  circles of :data:`MAX_SLICES` or fewer equal slices across its long axis (GEOS via
  shapely: the oriented envelope, the slices and the circles). Each circle's radius is
  then taken as the farthest vertex of its slice from its centre, so it holds the
  slice whatever GEOS's circle tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

MAX_SLICES = 32  # most columns covering one prism
EXACT_VERTICES = 12  # prisms with at most this many vertices are searched by their own
ROUND = 0.5  # polygon area / enclosing-circle area at or above which one circle covers it


@dataclass(frozen=True)
class Columns:
    """Every zone as spheres and vertical columns (local ENU m): ``owner`` maps each
    column back to its zone's index in the scenario; ``polygon`` maps a
    column that is a vertex of an exactly searched prism to its polygon (else -1)."""

    sphere_centers: np.ndarray  # (s, 3)
    sphere_radii: np.ndarray  # (s,)
    centers: np.ndarray  # (k, 2)
    radii: np.ndarray  # (k,)
    floors: np.ndarray  # (k,)
    ceilings: np.ndarray  # (k,), may be inf
    owner: np.ndarray  # (k,)
    polygon: np.ndarray  # (k,) index into ``rings``, or -1
    rings: tuple  # (V, 2) polygons of the prisms searched exactly
    covered: bool  # some prism is covered by circles (conservative, not exact)

    @classmethod
    def of(cls, zones) -> Columns:
        """The columns of a :class:`~uavplan.world.zones.Zones`: prisms of at most
        :data:`EXACT_VERTICES` vertices by their vertices (columns of radius 0) and
        polygons, larger ones by covering circles."""
        s = zones.spheres
        if zones.only_spheres:  # no columns, and no import of the solids' module
            none = np.zeros(0)
            return cls(s.centers, s.radii, np.zeros((0, 2)), none, none, none,
                       np.zeros(0, np.intp), np.zeros(0, np.intp), (), False)
        cyl, prisms = zones.cylinders, zones.prisms
        exact = prisms.counts <= EXACT_VERTICES
        rows = np.flatnonzero(exact)
        rings = tuple(prisms.vertices[r, :prisms.counts[r]] for r in rows)
        vertex_row = np.repeat(rows, prisms.counts[rows])
        centers, radii, pick = _cover(prisms.take(~exact))
        pick = np.flatnonzero(~exact)[pick]
        which = np.concatenate([pick, vertex_row]).astype(np.intp)
        return cls(
            sphere_centers=s.centers, sphere_radii=s.radii,
            centers=np.vstack([cyl.centers, centers, *rings]) if rings else
            np.vstack([cyl.centers, centers]),
            radii=np.concatenate([cyl.radii, radii, np.zeros(len(vertex_row))]),
            floors=np.concatenate([cyl.floors, prisms.floors[which]]),
            ceilings=np.concatenate([cyl.ceilings, prisms.ceilings[which]]),
            owner=np.concatenate([cyl.index, prisms.index[which]]).astype(np.intp),
            polygon=np.concatenate([np.full(len(cyl.radii) + len(pick), -1),
                                    np.repeat(np.arange(len(rows)), prisms.counts[rows])]
                                   ).astype(np.intp),
            rings=rings,
            covered=bool((~exact).any()),
        )

    def discs(self, clearance: float, low, high):
        """What a track flown at altitudes in ``[low, high]`` must keep out of to clear
        every zone by ``clearance`` m (> 0 for exactly searched prisms): plan-view discs,
        centres (n, 2) and radii (n,) in m, and the prisms' polygons with the distance
        to keep from each (:class:`uavplan.planning.exact.Polygons`, None without any). ``low``
        and ``high`` are scalars or one value per sphere then per column (the order of
        :meth:`gaps`)."""
        from .exact import Polygons

        count = len(self.sphere_radii) + len(self.radii)
        low = np.broadcast_to(np.asarray(low, float), (count,))
        high = np.broadcast_to(np.asarray(high, float), (count,))
        s = len(self.sphere_radii)
        z = self.sphere_centers[:, 2]
        dz = np.maximum(np.maximum(low[:s] - z, z - high[:s]), 0.0)
        reach = self.sphere_radii + clearance
        sphere = dz < reach
        sphere_r = np.sqrt(reach[sphere] ** 2 - dz[sphere] ** 2)
        below, above = low[s:] - self.ceilings, self.floors - high[s:]
        dz = np.maximum(np.maximum(below, above), 0.0)
        column = (dz < clearance) | ((below <= 0.0) & (above <= 0.0))  # near, or overlapping
        column_r = self.radii + np.sqrt(np.maximum(clearance**2 - dz**2, 0.0))
        first = np.unique(self.polygon[self.polygon >= 0], return_index=True)[1] \
            + int((self.polygon < 0).sum())  # each polygon's first vertex column
        active = column[first]
        polygons = (Polygons([self.rings[i] for i in np.flatnonzero(active)],
                             column_r[first][active]) if active.any() else None)
        return (np.vstack([self.sphere_centers[sphere, :2], self.centers[column]]),
                np.concatenate([sphere_r, column_r[column]]), polygons)

    @cached_property
    def _polygons(self) -> np.ndarray:
        """The exactly searched prisms' GEOS polygons, built once."""
        import shapely

        return shapely.polygons([shapely.linearrings(r) for r in self.rings])

    def gaps(self, point: np.ndarray) -> np.ndarray:
        """Plan-view distance (m) from ``point`` (x, y) to every sphere's widest disc
        then every column's footprint (a prism vertex's: its polygon, 0 inside)."""
        import shapely

        centers = np.vstack([self.sphere_centers[:, :2], self.centers])
        radii = np.concatenate([self.sphere_radii, self.radii])
        gap = np.maximum(np.linalg.norm(centers - point[:2], axis=1) - radii, 0.0)
        if self.rings:
            polygon = shapely.distance(shapely.Point(point[:2]), self._polygons)
            mine = self.polygon >= 0
            gap[len(self.sphere_radii):][mine] = polygon[self.polygon[mine]]
        return gap


def _cover(prisms) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Circles (centres (k, 2), radii (k,), owning prism's row (k,)) whose union holds
    every prism's polygon: one per round polygon, slices across the long axis otherwise."""
    if not len(prisms.index):
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.intp)
    import shapely

    real = ~prisms._pad
    rings = shapely.linearrings(prisms.vertices[real], indices=np.nonzero(real)[0])
    polygons = shapely.polygons(rings)
    box = shapely.get_coordinates(shapely.oriented_envelope(polygons)).reshape(-1, 5, 2)[:, :4]
    side_a, side_b = box[:, 1] - box[:, 0], box[:, 3] - box[:, 0]
    long_a = np.hypot(*side_a.T) >= np.hypot(*side_b.T)
    major = np.where(long_a[:, None], side_a, side_b)
    minor = np.where(long_a[:, None], side_b, side_a)
    ratio = shapely.area(polygons) / (math.pi * shapely.minimum_bounding_radius(polygons) ** 2)
    width = np.maximum(np.hypot(*minor.T), 1e-9)
    slices = np.where(ratio >= ROUND, 1, np.clip(np.ceil(np.hypot(*major.T) / width),
                                                 1, MAX_SLICES)).astype(np.intp)
    owner = np.repeat(np.arange(len(slices)), slices)
    part = np.arange(len(owner)) - np.repeat(np.cumsum(slices) - slices, slices)
    lo = (part / slices[owner])[:, None] * major[owner]
    hi = ((part + 1) / slices[owner])[:, None] * major[owner]
    corner = box[owner, 0]
    pieces = polygons[owner]
    cut = slices[owner] > 1
    strips = shapely.polygons(np.stack([corner + lo, corner + hi, corner + hi + minor[owner],
                                        corner + lo + minor[owner]], axis=1)[cut])
    pieces[cut] = shapely.intersection(pieces[cut], strips)
    keep = ~shapely.is_empty(pieces)
    pieces, owner = pieces[keep], owner[keep]
    centers = shapely.get_coordinates(shapely.centroid(shapely.minimum_bounding_circle(pieces)))
    xy, which = shapely.get_coordinates(pieces, return_index=True)
    radii = np.zeros(len(pieces))
    np.maximum.at(radii, which, np.hypot(*(xy - centers[which]).T))
    return centers, radii * (1.0 + 1e-12) + 1e-9, owner
