"""No-fly zones: one model for every shape, with exact, vectorised distances.

Three solids, in the scenario's local ENU metres: **spheres** (:mod:`uavplan.world.spheres`,
the paper's zones), vertical **cylinders** and **prisms** (:mod:`uavplan.world.solids`). Each
shape class defines, once, the exact distance from straight segments to its solids as
numpy arrays (many segments x many zones; no Python loop over zones or segments):
:meth:`clearance` is the signed clearance of a segment (the 3D distance from the segment
to the solid; when the segment enters it, minus the depth of its deepest point, a point's
depth being its distance to the solid's boundary — so a segment that passes straight
through, both ends outside, is negative too), and :meth:`footprint_gap` the same in plan
view, which the fence export needs. :class:`Zones` holds one set of each kind in the
scenario's order, and every consumer — the swarm cost (:mod:`uavplan.planning.cost`), the
climb and landing columns (:mod:`uavplan.planning.flyable`), the exporter's reduction and
flown-leg check, ``check``, ``check-flight``, the fence, GeoJSON and the plot — asks it.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .spheres import BLOCK, Spheres, spheres_clearance

if TYPE_CHECKING:
    from .solids import Cylinders, Prisms

KINDS = ("sphere", "cylinder", "prism")


class Zones:
    """A scenario's no-fly zones, at most one shape set of each kind; ``kind[i]`` names zone
    i's shape.

    Zone i of the scenario is the ``shapes`` entry with ``index == i``; every method that
    returns a per-zone array returns it in the scenario's order. ``shapes`` holds only the
    kinds given, so a scene of spheres never imports :mod:`uavplan.world.solids`; the
    ``cylinders`` and ``prisms`` of a scene without any are empty sets made on demand.
    """

    def __init__(self, *shapes) -> None:
        kinds = [s.kind for s in shapes]
        if len(set(kinds)) != len(kinds) or not set(kinds) <= set(KINDS):
            raise ValueError(f"one shape set per kind of {KINDS}, got {kinds}")
        self.shapes = tuple(sorted(shapes, key=lambda s: KINDS.index(s.kind)))

    @classmethod
    def from_spheres(cls, centers, radii) -> Zones:
        centers = np.asarray(centers, float).reshape(-1, 3)
        radii = np.asarray(radii, float).reshape(-1)
        return cls(Spheres(np.arange(len(radii)), centers, radii))

    def _of(self, kind: str):
        return next((s for s in self.shapes if s.kind == kind), None)

    @cached_property
    def spheres(self) -> Spheres:
        return self._of("sphere") or Spheres.empty()

    @cached_property
    def cylinders(self) -> Cylinders:
        from .solids import Cylinders

        return self._of("cylinder") or Cylinders.empty()

    @cached_property
    def prisms(self) -> Prisms:
        from .solids import Prisms

        return self._of("prism") or Prisms.empty()

    @property
    def count(self) -> int:
        return sum(len(s.index) for s in self.shapes)

    @property
    def only_spheres(self) -> bool:
        return all(s.kind == "sphere" or len(s.index) == 0 for s in self.shapes)

    @cached_property
    def kind(self) -> np.ndarray:
        out = np.empty(self.count, dtype=object)
        for s in self.shapes:
            out[s.index] = s.kind
        return out

    def take(self, keep: np.ndarray) -> Zones:
        """The zones where ``keep`` (n,) bool holds, renumbered in order."""
        keep = np.asarray(keep, bool)
        new = np.cumsum(keep) - 1
        parts = []
        for s in self.shapes:
            mine = keep[s.index]
            part = s.take(mine)
            parts.append(type(part)(new[part.index], *[getattr(part, f) for f in
                                                        part.__dataclass_fields__ if f != "index"]))
        return Zones(*parts)

    def clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Signed clearance (N, n), m, of segments a->b (N, 3 each) to every zone, exact:
        the 3D distance to the solid; negative when the segment enters it."""
        a = np.asarray(a, float).reshape(-1, 3)
        b = np.asarray(b, float).reshape(-1, 3)
        out = np.empty((len(a), self.count))
        for s in self.shapes:
            if len(s.index):
                out[:, s.index] = s.clearance(a, b)
        return out

    def footprint_gap(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Plan-view clearance (N, n) of segments a->b to every zone's footprint (the widest
        section of a sphere); negative where the segment's projection enters it."""
        a = np.asarray(a, float).reshape(-1, 3)
        b = np.asarray(b, float).reshape(-1, 3)
        out = np.empty((len(a), self.count))
        for s in self.shapes:
            if len(s.index):
                out[:, s.index] = s.footprint_gap(a, b)
        return out

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) low and high corners of boxes that hold the solids (high z may be inf)."""
        low, high = np.empty((self.count, 3)), np.empty((self.count, 3))
        for s in self.shapes:
            low[s.index], high[s.index] = s.boxes()
        return low, high

    def limits(self) -> np.ndarray:
        """(n, 2) lowest and highest z of each zone (the ceiling may be inf)."""
        out = np.empty((self.count, 2))
        for s in self.shapes:
            out[s.index] = s.limits()
        return out

    def outlines(self) -> list[np.ndarray]:
        """Each zone's footprint as x-y polygon vertices (m), circles as 72-gons."""
        out: list = [None] * self.count
        for s in self.shapes:
            for i, outline in zip(s.index, s.outlines(), strict=True):
                out[int(i)] = outline
        return out

    def to_dicts(self) -> list[dict]:
        out: list = [None] * self.count
        for s in self.shapes:
            for i, entry in zip(s.index, s.to_dicts(), strict=True):
                out[int(i)] = entry
        return out

    def bounding_spheres(self, z_low: float, z_high: float) -> tuple[np.ndarray, np.ndarray]:
        """Centres (n, 3) and radii (n,) of spheres holding each solid's part that is
        nearest to any point with z in [z_low, z_high] (the sphere itself for spheres)."""
        centers, radii = np.empty((self.count, 3)), np.empty(self.count)
        s = self.spheres
        centers[s.index], radii[s.index] = s.centers, s.radii
        for shape in self.shapes:
            if shape.kind == "sphere" or not len(shape.index):
                continue
            low, high = shape.boxes()
            lo = np.minimum(np.maximum(low[:, 2], z_low), high[:, 2])
            hi = np.maximum(np.minimum(high[:, 2], z_high), low[:, 2])
            mid_xy = 0.5 * (low[:, :2] + high[:, :2])
            if shape.kind == "cylinder":
                reach = shape.radii
                mid_xy = shape.centers
            else:
                reach = np.sqrt(((shape.vertices - mid_xy[:, None]) ** 2).sum(axis=2)).max(axis=1)
            centers[shape.index] = np.column_stack([mid_xy, 0.5 * (lo + hi)])
            radii[shape.index] = np.hypot(reach, 0.5 * (hi - lo))
        return centers, radii

    def polyline_clearance(self, points: np.ndarray, near: float = 1.0) -> float:
        """Smallest signed clearance (m) of the polyline ``points`` (n, 3) to any zone:
        exact, inf without zones. Spheres as :func:`spheres_clearance`;
        the other solids pruned by their boxes' distance to blocks of segments."""
        points = np.asarray(points, dtype=float)
        s = self.spheres
        best = spheres_clearance(points, s.centers, s.radii, near) if len(s.index) else math.inf
        if len(points) == 1:
            points = np.vstack([points, points])
        for shape in self.shapes:
            if shape.kind == "sphere" or not len(shape.index):
                continue
            bound = max(min(best, near), 1e-3)  # positive: the search bound only grows
            best = min(best, _pruned_min(points, shape, bound))
        return float(best)


def _pruned_min(points: np.ndarray, shape, near: float) -> float:
    """Exact min clearance of a polyline to ``shape``'s solids, testing only the (segment,
    solid) pairs whose block of segments has a box within the current bound of the
    solid's box; the bound starts at ``near`` and grows only while no solid is that
    close, so the result is exact. All blocks at once: no loop over blocks or solids."""
    low_z, high_z = shape.boxes()
    n_seg = len(points) - 1
    starts = np.arange(0, n_seg, BLOCK)
    ends = np.minimum(starts + BLOCK, n_seg)
    low = np.minimum.reduceat(points[:-1], starts)
    low = np.minimum(low, np.minimum.reduceat(points[1:], starts))
    high = np.maximum(np.maximum.reduceat(points[:-1], starts),
                      np.maximum.reduceat(points[1:], starts))
    gap = np.maximum(low[:, None] - high_z[None], 0.0) + np.maximum(low_z[None] - high[:, None],
                                                                    0.0)
    gap = np.sqrt(np.einsum("bzk,bzk->bz", gap, gap))  # (blocks, solids)
    bound = near
    while True:
        block, zone = np.nonzero(gap < bound)
        if len(block):
            count = (ends - starts)[block]
            seg = np.repeat(starts[block], count) + (
                np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
            best = float(shape.pair_clearance(points[:-1][seg], points[1:][seg],
                                              np.repeat(zone, count)).min())
        else:
            best = math.inf
        if best < bound or not math.isfinite(bound):
            return best
        bound = bound * 8.0 if bound < 1e12 else math.inf
