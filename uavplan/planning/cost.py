"""The path cost of the paper (eqs. 3-6), evaluated for a whole swarm at once.

    F = C_path + C_NFZ

``C_path`` (eq. 4) is the polyline length of the M path samples, metres.

Eq. (5) is garbled as printed (it subtracts a *sum of distances* from 1, which
rewards flying far from every zone and is negative almost everywhere). Its
evident intent, and the form of the code it descends from, is a penalty that is
zero outside every zone and grows with depth inside. We implement

    C_NFZ = beta * L0 / M * ( sum_i sum_j max(0, 1 - d_ij / R_i)
                              + sum_j sum_axis out_of_bounds_j,axis / extent_axis )

where d_ij is the exact distance (m) from the centre of zone i to the straight
segment between samples j and j+1 (so nothing hides between samples), R_i =
radius_i + clearance is the inflated radius, L0 is the straight start-goal
distance, M the number of samples and beta = 100. A segment through a zone's
centre costs beta * L0 / M, so a path that dives through a zone costs many times
its own length: a violating path never beats a clear one. Scaling by L0 / M keeps
the penalty in metres and independent of M. The bounds term counts samples.

Evaluation is exact but pruned: a zone can only touch a segment whose midpoint
is within R_i + half the segment's length of its centre. With few zones that test
runs for all pairs as one matrix product; with many, a segment gets the zones a
grid of cubes lists for its midpoint's cell, from the finest of a few grids (cells 4x
larger each) whose cells cover its length. Only the surviving pairs get the exact
distance; every other pair has depth 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..world.spheres import segment_squared_distances, surface_clearance  # noqa: F401 (re-exported)

PENALTY_WEIGHT = 100.0  # beta
_PRUNE_SLACK = 1e-6  # m added to the pruning reach, so rounding never drops a touching pair
_GRID_ADVANTAGE = 64  # bin zones only if a cell lists at most 1/64 of them on average
_GRID_MAX_CELLS = 256  # cells along the longest side at most
_GRID_MAX_TOTAL = 4_000_000  # cells in all at most
_GRID_MAX_ENTRIES = 4_000_000  # (cell, zone) candidates a grid build may test
_PAIR_CHUNK = 1 << 20  # segment-zone pairs per block of the exact distances
# Relative bound on the rounding of the six-term pruning product, per squared term
# (|m|^2 + h^2 + |c|^2 + R^2 bound the sum of the terms' magnitudes twice over).
_ROUNDING = 32 * float(np.finfo(float).eps)
_EXACT_COST = 16.0  # an exact segment distance costs about this many pruning-product pairs
_GRID_GROWTH = 2.0  # each coarser zone grid has cells this many times larger
_GRID_APRON = 0.25  # of the extent: zone grids reach this far beyond the bounds
_GRID_SPLIT = 2  # a solid grid's cells are cut this many times along each axis for its lists


@dataclass(frozen=True, eq=False)
class SwarmCost:
    """Cost of many sampled paths against one scenario's zones and bounds."""

    centers: np.ndarray  # (n, 3) m
    radii: np.ndarray  # (n,) inflated radii R_i = radius + clearance, m
    bounds_min: np.ndarray  # (3,) m
    bounds_max: np.ndarray  # (3,) m
    scale: float  # beta * L0 / M, m per unit of violation
    solids: tuple[SolidCost, ...] = ()  # cylinders and prisms (:func:`solid_costs`)
    # samples outside the terrain band (uavplan.planning.terrain_cost); None: flat ground
    terrain: Callable[[np.ndarray], np.ndarray] | None = None

    def __call__(self, paths: np.ndarray) -> np.ndarray:
        """Cost (P,), metres, of ``paths`` (P, M, 3) of local ENU samples."""
        xyz, steps, lengths = _flat_steps(paths)
        violation = self._violation(paths.shape, xyz, steps, lengths)
        return lengths.sum(axis=1) + self.scale * violation

    def _violation(self, shape, xyz, steps, lengths) -> np.ndarray:
        """Unitless violation (P,): summed NFZ depth ratios plus out-of-bounds ratios."""
        n_paths, n_samples, _ = shape
        total = np.zeros(n_paths)
        mid = _midpoints(xyz, steps, n_samples) if len(self.radii) or self.solids else None
        if len(self.radii):
            depth, segment = self._zone_depths(xyz, steps, lengths.ravel(), n_samples, mid)
            total += np.bincount(segment // n_samples, weights=depth, minlength=n_paths)
        for solid in self.solids:  # one pass per shape type, each over all its pairs
            depth, segment = solid.depths(xyz, steps, lengths.ravel(), n_samples, mid)
            total += np.bincount(segment // n_samples, weights=depth, minlength=n_paths)
        extent = np.maximum(self.bounds_max - self.bounds_min, 1.0)[:, None]
        outside = np.maximum(self.bounds_min[:, None] - xyz, 0.0)
        outside += np.maximum(xyz - self.bounds_max[:, None], 0.0)
        outside /= extent
        total += outside.sum(axis=0).reshape(n_paths, n_samples).sum(axis=1)
        if self.terrain is not None:
            total += self.terrain(xyz).reshape(n_paths, n_samples).sum(axis=1)
        return total

    def _zone_depths(self, xyz, steps, lengths, n_samples, mid=None
                     ) -> tuple[np.ndarray, np.ndarray]:
        """Depths max(0, 1 - d_ij / R_i) and flat segment indices j of the pairs that can touch.

        Segment j runs from ``xyz[:, j]`` by ``steps[:, j]`` (midpoint ``mid[:, j]``,
        :func:`_midpoints`). Exact, but computed only for candidate pairs
        (:meth:`_candidates`); every other pair is provably outside its zone and has depth 0.
        """
        if mid is None:
            mid = _midpoints(xyz, steps, n_samples)
        segment, zone = self._candidates(mid, 0.5 * lengths[:-1])
        d = steps[:, segment]
        to_center = self._centers_by_axis[:, zone] - xyz[:, segment]
        dd = np.maximum(lengths[segment] ** 2, 1e-300)
        t = np.clip(np.einsum("kn,kn->n", to_center, d) / dd, 0.0, 1.0)
        to_center -= t * d
        dist = np.sqrt(np.einsum("kn,kn->n", to_center, to_center))
        return np.maximum(0.0, 1.0 - dist / self.radii[zone]), segment

    def _candidates(self, mid: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, zone) pairs that may touch, for midpoints (3, N) and half-lengths (N,):
        :func:`grid_pairs` over :attr:`_grids`, the rest by :meth:`_reaching`."""
        return grid_pairs(self._grids, self._reaching, mid, half)

    def _reaching(self, mid: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, zone) pairs whose midpoint is within R_i + half-length, by one product."""
        half = half + _PRUNE_SLACK
        # [-2c, |c|^2 - R^2, 1, -2R] . [m, 1, |m|^2 - h^2, h] = |m - c|^2 - (R + h)^2, with m
        # and c relative to the bounds' centre: the rounding scales with |m|^2 and |c|^2.
        # Each row is lowered by a bound on that rounding, so no touching pair is dropped.
        rows = np.empty((6, mid.shape[1]))
        np.subtract(mid, self._reference[:, None], out=rows[:3])
        rows[3] = 1.0
        square = np.einsum("kn,kn->n", rows[:3], rows[:3])
        h2 = half * half
        rows[4] = square * (1.0 - _ROUNDING) - h2 * (1.0 + _ROUNDING)
        rows[5] = half
        zone, segment = np.divmod(np.flatnonzero(self._zone_rows @ rows < 0.0), mid.shape[1])
        return segment, zone

    @cached_property
    def _centers_by_axis(self) -> np.ndarray:
        """Zone centres (3, n), contiguous per axis for fast gathers."""
        return np.ascontiguousarray(self.centers.T)

    @cached_property
    def _reference(self) -> np.ndarray:
        """(3,) centre of the bounds: the pruning product works relative to it."""
        return 0.5 * (np.asarray(self.bounds_min, float) + np.asarray(self.bounds_max, float))

    @cached_property
    def _zone_rows(self) -> np.ndarray:
        """(n, 6) zone factors of the pruning product in :meth:`_reaching`."""
        centers = self.centers - self._reference
        rows = np.empty((len(self.radii), 6))
        rows[:, :3] = -2.0 * centers
        square = np.einsum("ij,ij->i", centers, centers)
        rows[:, 3] = square * (1.0 - _ROUNDING) - self.radii**2 * (1.0 + _ROUNDING)
        rows[:, 4] = 1.0
        rows[:, 5] = -2.0 * self.radii
        return rows

    @cached_property
    def _grids(self) -> list[ZoneGrid]:
        """Zone grids over the bounds, finest first, each :data:`_GRID_GROWTH`
        times coarser (covering longer segments) than the one before; empty when few
        zones make binning pointless."""
        grids: list[ZoneGrid] = []
        grid = ZoneGrid.build(self.centers, self.radii, self.bounds_min, self.bounds_max)
        while grid is not None:
            grids.append(grid)
            grid = ZoneGrid.build(self.centers, self.radii, self.bounds_min, self.bounds_max,
                                  side=grid.cell * _GRID_GROWTH)
        return grids

    def tests_per_segment(self, half: float) -> float:
        """About how many zone tests a path segment of half length ``half`` (m) costs, in
        units of one pruning-product pair (an exact distance counts :data:`_EXACT_COST`):
        the zones the finest grid covering it lists per cell of the bounds (every list
        falls in them), else all zones."""
        extra = sum(solid.tests_per_segment(half) for solid in self.solids)
        for grid in self._grids:
            if half <= grid.reach:  # the mean list of a cell in the bounds
                return _EXACT_COST * len(grid.members) / grid.cells_in(self.bounds_min,
                                                                       self.bounds_max) + extra
        return float(len(self.radii)) + extra

    @property
    def _grid(self) -> ZoneGrid | None:
        """The finest grid, or None."""
        return self._grids[0] if self._grids else None


def grid_pairs(
    grids: list, reaching: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    mid: np.ndarray, half: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(segment, zone) pairs that may touch, for midpoints (3, N) and half-lengths (N,) m.

    NaN midpoints (the steps between two paths) have no pairs. A segment goes to the
    finest of ``grids`` (finest first) whose cell lists cover its half length and
    midpoint; a segment no grid covers is tested against all zones by ``reaching``.
    Each segment is judged by exactly one of them.
    """
    if not grids:
        return reaching(mid, half)  # NaN midpoints fail its test
    segments, zones = [], []
    remaining = None  # the segments no grid so far took: at first all of them
    for grid in grids:
        if remaining is None:  # no gather: NaN midpoints fit no cell, and stay out
            cell, fits = grid.locate(mid, half)
            taken = np.flatnonzero(fits)
            remaining = np.flatnonzero(~fits & ~np.isnan(mid[0]))
        else:
            cell, fits = grid.locate(mid[:, remaining], half[remaining])
            taken = remaining[fits]
            remaining = remaining[~fits]
        which, zone = grid.listed(cell)
        segments.append(taken[which])
        zones.append(zone)
        if len(remaining) == 0:
            break
    if len(remaining):
        rest_segment, rest_zone = reaching(mid[:, remaining], half[remaining])
        segments.append(remaining[rest_segment])
        zones.append(rest_zone)
    if len(segments) == 1:
        return segments[0], zones[0]
    return np.concatenate(segments), np.concatenate(zones)


def _cell_boxes(first: np.ndarray, size: np.ndarray, total: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every cell of every zone's box of cells: (zone, ix, iy, iz), one row per cell, for
    boxes starting at cell ``first`` (n, 3) of ``size`` (n, 3) cells, ``total`` per zone."""
    zone = np.repeat(np.arange(len(first)), total)
    offset = np.arange(len(zone)) - np.repeat(np.cumsum(total) - total, total)
    iz = first[zone, 2] + offset % size[zone, 2]
    offset //= size[zone, 2]
    iy = first[zone, 1] + offset % size[zone, 1]
    ix = first[zone, 0] + offset // size[zone, 1]
    return zone, ix, iy, iz


def _box_lists(low, high, origin, side, shape, span, first, size, total
               ) -> tuple[np.ndarray, np.ndarray]:
    """Cell lists (starts, members) of the boxes ``low``..``high`` (n, 3) in the grid of
    cubes of ``side`` (m) from ``origin``, ``shape`` cells: box i is listed in every cell
    of its candidate block (``first``, ``size``, ``total`` cells) whose Euclidean gap to
    it is at most ``span``; each cell's list in increasing box order."""
    zone, ix, iy, iz = _cell_boxes(first.astype(np.intp), size, total)
    cell_low = origin + side * np.column_stack([ix, iy, iz])
    gap = np.maximum(cell_low - high[zone], 0.0)
    gap += np.maximum(low[zone] - (cell_low + side), 0.0)
    near = np.einsum("ij,ij->i", gap, gap) <= span * span
    cell = (ix[near] * shape[1] + iy[near]) * shape[2] + iz[near]
    zone = zone[near]
    counts = np.bincount(cell, minlength=int(np.prod(shape)))
    order = np.argsort(cell, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.intp)
    return starts, zone[order].astype(np.intp)


@dataclass(frozen=True, eq=False)
class ZoneGrid:
    """Cubic cells over the bounds listing the zones a short segment may touch.

    Zone i is listed in a cell when its centre is within R_i + ``reach`` of the
    cell (a box). A segment of half length h <= ``reach`` whose midpoint m lies in
    the cell can only come within R_i of centre c if |m - c| <= R_i + h, so every
    zone it may touch is listed: the pruning is exact. A planar scene has one
    layer of cells.
    """

    origin: np.ndarray  # (3,) m, corner of cell (0, 0, 0)
    cell: float  # m, side of a cell
    shape: tuple[int, int, int]  # cells along x, y and z
    reach: float  # m, longest half segment a cell's list covers
    starts: np.ndarray  # (cells + 1,) cell k lists members[starts[k]:starts[k + 1]]
    members: np.ndarray  # zone indices, cell after cell

    @classmethod
    def build(cls, centers, radii, bounds_min, bounds_max, side: float | None = None
              ) -> ZoneGrid | None:
        """The grid for these zones, or None when its lists would not be much shorter than n.

        It covers the bounds and :data:`_GRID_APRON` of their extent beyond every
        side (spline samples overshoot the bounds). ``side`` (m) is the cell size; by
        default half the mean x-y spacing of the zones, with at most
        :data:`_GRID_MAX_CELLS` cells along any side and :data:`_GRID_MAX_TOTAL` in all.
        """
        n = len(radii)
        if n < _GRID_ADVANTAGE:
            return None
        extent = np.maximum(np.asarray(bounds_max, float) - bounds_min, 0.0)
        inner = max(float(extent[0] * extent[1]), 1e-9)  # the zones' x-y area
        apron = _GRID_APRON * extent
        extent = extent + 2 * apron
        if side is None:  # half the zones' spacing or radius, within the cell limits
            side = max(0.5 * float(np.sqrt(inner / n)), 0.5 * float(np.median(radii)),
                       float(extent.max()) / _GRID_MAX_CELLS,
                       float(np.prod(np.maximum(extent, 1e-9))) ** (1 / 3) / _GRID_MAX_TOTAL
                       ** (1 / 3))
        origin = np.asarray(bounds_min, float) - apron
        while True:  # coarser cells until the lists fit in _GRID_MAX_ENTRIES
            if side > float(extent.max()):
                return None
            shape = np.maximum(np.ceil(extent / side), 1).astype(np.intp)
            reach = 0.5 * side
            # Candidate cells per zone: the cell box around its reach; then the exact test.
            span = (radii + reach + _PRUNE_SLACK)[:, None]
            first = np.clip(np.floor((centers - span - origin) / side), 0, shape - 1)
            last = np.clip(np.floor((centers + span - origin) / side), 0, shape - 1)
            size = (last - first + 1).astype(np.intp)  # (n, 3) cells along x, y, z
            total = size.prod(axis=1)
            if total.sum() <= _GRID_MAX_ENTRIES:
                break
            side *= _GRID_GROWTH
        zone, ix, iy, iz = _cell_boxes(first.astype(np.intp), size, total)
        index = np.column_stack([ix, iy, iz])
        low = origin + side * index
        gap = np.maximum(low - centers[zone], 0.0)
        gap += np.maximum(centers[zone] - (low + side), 0.0)
        near = np.einsum("ij,ij->i", gap, gap) <= span[zone, 0] ** 2
        cell = (ix[near] * shape[1] + iy[near]) * shape[2] + iz[near]
        zone = zone[near]
        counts = np.bincount(cell, minlength=int(shape.prod()))
        if counts.mean() * _GRID_ADVANTAGE > n:  # exact tests on the lists would cost more
            return None
        order = np.argsort(cell, kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.intp)
        return cls(origin, side, tuple(int(k) for k in shape), reach, starts,
                   zone[order].astype(np.intp))

    @classmethod
    def build_boxes(cls, low, high, bounds_min, bounds_max, side: float | None = None
                    ) -> ZoneGrid | None:
        """The grid for solids held by boxes ``low``..``high`` (n, 3), or None: a solid is
        listed in every cell whose box comes within ``reach`` of its box (the Euclidean
        gap), so a segment of half length <= reach with its midpoint in the cell can
        touch only listed solids. Otherwise as :meth:`build`."""
        n = len(low)
        if n < _GRID_ADVANTAGE:
            return None
        extent = np.maximum(np.asarray(bounds_max, float) - bounds_min, 0.0)
        inner = max(float(extent[0] * extent[1]), 1e-9)
        apron = _GRID_APRON * extent
        extent = extent + 2 * apron
        origin = np.asarray(bounds_min, float) - apron
        top = origin + extent
        low = np.minimum(np.maximum(low, origin), np.maximum(high, origin))  # no infinities
        high = np.maximum(np.minimum(high, top), low)
        if side is None:
            size = np.median(0.5 * (high - low).max(axis=1))
            side = max(0.5 * float(np.sqrt(inner / n)), float(size),
                       float(extent.max()) / _GRID_MAX_CELLS,
                       float(np.prod(np.maximum(extent, 1e-9))) ** (1 / 3) / _GRID_MAX_TOTAL
                       ** (1 / 3))
        while True:
            if side > float(extent.max()):
                return None
            shape = np.maximum(np.ceil(extent / side), 1).astype(np.intp)
            reach = 0.5 * side
            span = reach + _PRUNE_SLACK
            first = np.clip(np.floor((low - span - origin) / side), 0, shape - 1)
            last = np.clip(np.floor((high + span - origin) / side), 0, shape - 1)
            size = (last - first + 1).astype(np.intp)
            total = size.prod(axis=1)
            if total.sum() <= _GRID_MAX_ENTRIES:
                break
            side *= _GRID_GROWTH
        starts, members = _box_lists(low, high, origin, side, shape, span, first, size, total)
        if len(members) / (len(starts) - 1) * _GRID_ADVANTAGE > n:  # the mean list
            return None
        return cls(origin, side, tuple(int(k) for k in shape), reach, starts, members)

    def refined(self, low, high, split: int) -> ZoneGrid:
        """This grid of boxes ``low``..``high`` (n, 3) (as given to :meth:`build_boxes`) with
        each cell cut into ``split`` x ``split`` x ``split`` cells: the same ``reach``,
        origin and covered region (so a segment goes to the same grid), shorter lists.
        Fewer cuts, or this grid, when the lists would exceed the build limits."""
        top = self.origin + self.cell * np.array(self.shape)
        low = np.minimum(np.maximum(low, self.origin), np.maximum(high, self.origin))
        high = np.maximum(np.minimum(high, top), low)
        span = self.reach + _PRUNE_SLACK
        for cuts in range(split, 1, -1):
            shape = np.array(self.shape, np.intp) * cuts
            side = self.cell / cuts
            first = np.clip(np.floor((low - span - self.origin) / side), 0, shape - 1)
            last = np.clip(np.floor((high + span - self.origin) / side), 0, shape - 1)
            size = (last - first + 1).astype(np.intp)
            total = size.prod(axis=1)
            if total.sum() > _GRID_MAX_ENTRIES or shape.prod() > _GRID_MAX_TOTAL:
                continue
            starts, members = _box_lists(low, high, self.origin, side, shape, span, first, size,
                                         total)
            return ZoneGrid(self.origin, side, tuple(int(k) for k in shape), self.reach, starts,
                            members)
        return self

    def cells_in(self, low: np.ndarray, high: np.ndarray) -> int:
        """How many cells overlap the box ``low``..``high`` (m)."""
        first = np.floor((np.asarray(low, float) - self.origin) / self.cell)
        last = np.floor((np.asarray(high, float) - self.origin) / self.cell)
        return int(np.prod(np.clip(last, 0, np.array(self.shape) - 1)
                           - np.clip(first, 0, np.array(self.shape) - 1) + 1))

    def listed(self, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every (k, zone) with ``zone`` listed in cell ``cells[k]``, as two flat arrays."""
        first = self.starts[cells]
        counts = self.starts[cells + 1] - first
        which = np.repeat(np.arange(len(cells)), counts)
        offset = np.arange(len(which)) - np.repeat(np.cumsum(counts) - counts, counts)
        return which, self.members[first[which] + offset]

    def locate(self, mid: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat cell indices of the midpoints (3, N) with half lengths (N,) that the lists
        cover, and which those are ((N,) bool)."""
        index = mid - self.origin[:, None]
        index /= self.cell
        np.floor(index, out=index)
        fits = half <= self.reach
        for axis in range(3):  # False for NaN midpoints too
            fits &= (index[axis] >= 0) & (index[axis] < self.shape[axis])
        index = index[:, fits].astype(np.intp)
        return (index[0] * self.shape[1] + index[1]) * self.shape[2] + index[2], fits


@dataclass(frozen=True, eq=False)
class SolidCost:
    """The depth penalty of one shape type other than spheres (cylinders or prisms).

    For segment j and solid i, with c_ij the signed clearance of the segment
    (:meth:`uavplan.world.solids.Prisms.pair_clearance` with ``exact=False``: the exact 3D
    distance to the solid, minus the depth of its deepest point when it enters — for a
    non-convex prism only a lower bound of that depth, from the ends and nine samples,
    since this is a steering term; every c_ij >= 0 is exact, so the penalty is zero
    exactly where the exact one is, and feasibility is judged exactly elsewhere,
    :func:`uavplan.planning.flyable.required_clearance`), the depth ratio is
    ``max(0, I - c_ij) / (s_i + I)``, I = clearance + planning margin and s_i the
    solid's size (cylinder radius; prism: radius of a disc of its area) — for a sphere
    of radius s_i this is exactly the sphere's ``max(0, 1 - d_ij / R_i)``. Candidate
    pairs come from grids of cubes listing every solid whose inflated box comes within
    half a cell of the cell (exact: a listed cell covers every segment that may touch),
    as for spheres.
    """

    shape: object  # uavplan.world.solids.Cylinders or Prisms, only the solids near the bounds
    inflate: float  # I, m
    bounds_min: np.ndarray
    bounds_max: np.ndarray

    @cached_property
    def _scale(self) -> np.ndarray:
        return self.shape.sizes() + self.inflate

    @cached_property
    def _boxes(self) -> tuple[np.ndarray, np.ndarray]:
        low, high = self.shape.boxes()
        return low - self.inflate, high + self.inflate

    @cached_property
    def _grids(self) -> list[ZoneGrid]:
        grids: list[ZoneGrid] = []
        low, high = self._boxes
        grid = ZoneGrid.build_boxes(low, high, self.bounds_min, self.bounds_max)
        while grid is not None:
            grids.append(grid)
            grid = ZoneGrid.build_boxes(low, high, self.bounds_min, self.bounds_max,
                                        side=grid.cell * _GRID_GROWTH)
        return grids

    @cached_property
    def _fine_grids(self) -> list[ZoneGrid]:
        """:attr:`_grids` with cells cut :data:`_GRID_SPLIT` times along each axis: each still
        takes the segments it took, and its lists are shorter (fewer candidate pairs)."""
        low, high = self._boxes
        return [grid.refined(low, high, _GRID_SPLIT) for grid in self._grids]

    def depths(self, xyz, steps, lengths, n_samples, mid=None) -> tuple[np.ndarray, np.ndarray]:
        """Depth ratios and flat segment indices of the pairs that may touch (``mid``: the
        segments' midpoints, :func:`_midpoints`, when the caller has them)."""
        if mid is None:
            mid = _midpoints(xyz, steps, n_samples)
        half = 0.5 * lengths[:-1]
        segment, zone = self._candidates(mid, half)
        if not len(segment):
            return np.zeros(0), segment
        center, radius = self._circles
        # Exact lower bounds first, the cheaper one first. Every point of a segment is
        # within its half length of the midpoint, so a pair whose midpoint is more than
        # half + I from the solid's enclosing circle (plan view) or from its floor..ceiling
        # passes neither the next bound nor has depth > 0; the reach is grown by more
        # than the next bound's tolerance (I 1e-9 and 1e-6 m) and rounding.
        m = mid[:, segment]
        reach = half[segment] + (self.inflate * (1.0 + 1e-9) + 2e-6)
        plan = np.hypot(m[0] - center[0, zone], m[1] - center[1, zone]) - radius[zone]
        height = np.maximum(self.shape.floors[zone] - m[2], m[2] - self.shape.ceilings[zone])
        keep = np.flatnonzero((plan <= reach) & (height <= reach))
        segment, zone = segment[keep], zone[keep]
        # Then the plan-view distance of the segment to the enclosing circle with the
        # height gap to floor..ceiling. Pairs it puts at least I away have depth 0 and
        # skip the exact distance.
        a, d = xyz[:, segment], steps[:, segment]
        to = center[:, zone] - a[:2]
        dd = d[0] * d[0] + d[1] * d[1]
        t = np.clip(np.divide(to[0] * d[0] + to[1] * d[1], dd, out=np.zeros_like(dd),
                              where=dd > 0.0), 0.0, 1.0)
        plan_view = np.maximum(np.hypot(to[0] - t * d[0], to[1] - t * d[1]) - radius[zone], 0.0)
        z_low = np.minimum(a[2], a[2] + d[2])
        z_high = np.maximum(a[2], a[2] + d[2])
        height = np.maximum(np.maximum(self.shape.floors[zone] - z_high,
                                       z_low - self.shape.ceilings[zone]), 0.0)
        near = np.flatnonzero(plan_view * plan_view + height * height
                              < self.inflate * self.inflate * (1.0 + 1e-9) + 1e-12)
        segment, zone = segment[near], zone[near]
        a = a[:, near].T
        b = a + d[:, near].T
        clear = self.shape.pair_clearance(a, b, zone, exact=False)
        return np.maximum(self.inflate - clear, 0.0) / self._scale[zone], segment

    @cached_property
    def _circles(self) -> tuple[np.ndarray, np.ndarray]:
        """(2, n) centres and (n,) radii of circles holding each solid's footprint."""
        shape = self.shape
        if hasattr(shape, "vertices"):
            center = 0.5 * (shape.vertices.min(axis=1) + shape.vertices.max(axis=1))
            radius = np.sqrt(((shape.vertices - center[:, None]) ** 2).sum(axis=2)).max(axis=1)
            radius = radius * (1.0 + 1e-12) + 1e-9
        else:
            center, radius = shape.centers, shape.radii
        return np.ascontiguousarray(center.T), radius

    def _candidates(self, mid, half) -> tuple[np.ndarray, np.ndarray]:
        return grid_pairs(self._fine_grids, self._reaching, mid, half)

    def _reaching(self, mid, half) -> tuple[np.ndarray, np.ndarray]:
        """(segment, zone) pairs whose midpoint is within half its length of an inflated box."""
        low, high = self._boxes
        segments, zones = [], []
        rows = max(1, _PAIR_CHUNK // max(len(low), 1))
        for first in range(0, mid.shape[1], rows):
            m = mid[:, first:first + rows].T[:, None, :]
            gap = np.maximum(low[None] - m, 0.0) + np.maximum(m - high[None], 0.0)
            reach = half[first:first + rows, None] + _PRUNE_SLACK
            seg, zone = np.nonzero(np.einsum("ijk,ijk->ij", gap, gap) <= reach * reach)
            segments.append(seg + first)
            zones.append(zone)
        return np.concatenate(segments), np.concatenate(zones)

    def tests_per_segment(self, half: float) -> float:
        for grid in self._grids:
            if half <= grid.reach:
                return 4 * _EXACT_COST * len(grid.members) / grid.cells_in(self.bounds_min,
                                                                           self.bounds_max)
        return 4.0 * len(self._scale)


def solid_costs(zones, inflate: float, bounds_min: np.ndarray, bounds_max: np.ndarray
                ) -> tuple[SolidCost, ...]:
    """A :class:`SolidCost` per non-sphere shape type with solids whose box, grown by
    ``inflate``, reaches the bounds box (the others cannot be near a path in the bounds)."""
    out = []
    for shape in (zones.cylinders, zones.prisms):
        if not len(shape.index):
            continue
        low, high = shape.boxes()
        gap = np.maximum(np.asarray(bounds_min) - high, 0.0) + np.maximum(
            low - np.asarray(bounds_max), 0.0)
        near = np.einsum("ij,ij->i", gap, gap) < inflate * inflate
        if not near.any():
            continue
        kept = shape.take(near)
        for part in (kept.groups() if hasattr(kept, "groups") else [kept]):  # prisms by size
            out.append(SolidCost(part, inflate, np.asarray(bounds_min, float),
                                 np.asarray(bounds_max, float)))
    return tuple(out)


def _midpoints(xyz: np.ndarray, steps: np.ndarray, n_samples: int) -> np.ndarray:
    """Midpoints (3, P*M - 1), m, of the steps; NaN for the steps from one path to the next
    (they have no pairs)."""
    mid = xyz[:, :-1] + 0.5 * steps
    mid[:, n_samples - 1 :: n_samples] = np.nan
    return mid


def _flat_steps(paths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples (3, P*M) axis-major, steps (3, P*M - 1) and step lengths (P, M), metres.

    Step j goes from sample j to j + 1; the step leaving a path's last sample
    leads into the next path and has its length set to 0.
    """
    n_paths, n_samples, _ = paths.shape
    xyz = np.ascontiguousarray(paths.transpose(2, 0, 1)).reshape(3, -1)
    steps = xyz[:, 1:] - xyz[:, :-1]
    lengths = np.empty(n_paths * n_samples)
    lengths[:-1] = np.sqrt(np.einsum("kn,kn->n", steps, steps))
    lengths = lengths.reshape(n_paths, n_samples)
    lengths[:, -1] = 0.0
    return xyz, steps, lengths

