"""The swarm's solid penalty (cylinders, prisms) equals the brute-force definition, the
refined cell lists change no pair, no order and no digit, and its steering clearance
differs from the exact one only inside non-convex prisms, by at most a sample spacing."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan.planning.cost import SolidCost, solid_costs
from uavplan.world.solids import Cylinders, Prisms
from uavplan.world.spheres import Spheres
from uavplan.world.zones import Zones


def _zones(rng, count: int, side: float) -> Zones:
    centers = rng.uniform(-0.1 * side, 1.1 * side, (count, 2))
    radii = rng.uniform(0.01, 0.04, count) * side
    floors = rng.choice([0.0, 10.0], count)
    ceilings = floors + rng.uniform(5.0, 120.0, count)
    ceilings[::7] = np.inf
    cylinders = Cylinders(np.arange(count), centers, radii, floors, ceilings)
    polygons = []
    for c, r in zip(centers, radii, strict=True):
        n = int(rng.integers(5, 9))  # one group of vertex counts
        angle = np.sort(rng.uniform(0, 2 * np.pi, n))
        reach = r * rng.uniform(0.4, 1.0, n)
        polygons.append(c[::-1] + np.column_stack([reach * np.cos(angle),
                                                    reach * np.sin(angle)]))
    prisms = Prisms.from_polygons(np.arange(count, 2 * count), polygons, floors, ceilings)
    return Zones(Spheres.empty(), cylinders, prisms)


def _paths(rng, side: float) -> np.ndarray:
    steps = rng.normal(0, side / 100, (40, 100, 3)) * [1, 1, 0.1]
    steps *= rng.choice([0.2, 1.0, 3.0, 12.0], (40, 100, 1))  # every grid level, and beyond
    return np.cumsum(steps, axis=1) + rng.uniform(0, side, (40, 1, 3)) * [1, 1, 0.4]


def _all_pairs(solid: SolidCost, path: np.ndarray, exact: bool) -> np.ndarray:
    """Signed clearances (N - 1, k) of every segment of ``path`` to every solid."""
    n, k = len(path) - 1, len(solid.shape.index)
    seg, zone = np.repeat(np.arange(n), k), np.tile(np.arange(k), n)
    return solid.shape.pair_clearance(path[:-1][seg], path[1:][seg], zone,
                                      exact=exact).reshape(n, k)


def _brute_force(solid: SolidCost, paths: np.ndarray) -> np.ndarray:
    """Summed depth ratios (P,): every segment against every solid, with the swarm's
    steering clearance (``exact=False``)."""
    out = []
    for path in paths:
        clear = _all_pairs(solid, path, exact=False)
        out.append((np.maximum(solid.inflate - clear, 0.0) / solid._scale).sum())
    return np.array(out)


def _depths(solid: SolidCost, paths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n_paths, n_samples, _ = paths.shape
    xyz = np.ascontiguousarray(paths.transpose(2, 0, 1)).reshape(3, -1)
    steps = xyz[:, 1:] - xyz[:, :-1]
    lengths = np.sqrt((steps * steps).sum(axis=0))
    lengths = np.append(lengths, 0.0).reshape(n_paths, n_samples)
    lengths[:, -1] = 0.0
    return solid.depths(xyz, steps, lengths.ravel(), n_samples)


@pytest.mark.parametrize("count", [30, 300])
def test_solid_penalty_is_exact_and_refined_lists_change_nothing(count):
    rng = np.random.default_rng(count)
    side = 1000.0
    zones = _zones(rng, count, side)
    paths = _paths(rng, side)
    solids = solid_costs(zones, 6.0, np.zeros(3), np.array([side, side, 100.0]))
    assert len(solids) >= 2
    for solid in solids:
        assert bool(solid._grids) == (len(solid.shape.index) >= 64)
        depth, segment = _depths(solid, paths)
        total = np.bincount(segment // paths.shape[1], weights=depth, minlength=len(paths))
        assert np.allclose(total, _brute_force(solid, paths), rtol=1e-12, atol=1e-12)
        assert (depth > 0.0).sum() > 50
        # The coarse cell lists (one cell per reach) give the same touching pairs in the same
        # order (pairs they list beyond what a segment can reach may pass the circle bound
        # with depth 0; adding 0 changes no sum), so the same totals to the last digit.
        coarse = SolidCost(solid.shape, solid.inflate, solid.bounds_min, solid.bounds_max)
        coarse.__dict__["_fine_grids"] = coarse._grids
        if solid._grids:
            assert all(f.cell < g.cell and f.reach == g.reach
                       for f, g in zip(solid._fine_grids, solid._grids, strict=True))
        same_depth, same_segment = _depths(coarse, paths)
        touch, same = depth > 0.0, same_depth > 0.0
        assert np.array_equal(segment[touch], same_segment[same])
        assert np.array_equal(depth[touch], same_depth[same])
        same_total = np.bincount(same_segment // paths.shape[1], weights=same_depth,
                                 minlength=len(paths))
        assert np.array_equal(total, same_total)


@pytest.mark.parametrize("count", [30])
def test_steering_clearance_is_exact_outside_and_a_bounded_lower_depth_inside(count):
    """``exact=False`` (the swarm's penalty) gives every clearance >= 0 bit for bit and
    every negative one negative or 0, never deeper than the exact deepest point and at
    most half a sample spacing of the part inside shallower; so the penalty is zero
    exactly where the exact one is (a zero-penalty swarm path is still clear)."""
    rng = np.random.default_rng(count)
    side = 1000.0
    zones = _zones(rng, count, side)
    paths = _paths(rng, side)
    solids = solid_costs(zones, 6.0, np.zeros(3), np.array([side, side, 100.0]))
    crossed = 0
    for solid in solids:
        for path in paths:
            exact = _all_pairs(solid, path, exact=True)
            steer = _all_pairs(solid, path, exact=False)
            outside = exact >= 0.0
            assert np.array_equal(steer[outside], exact[outside])
            assert np.all(steer[~outside] <= 0.0) and np.all(steer >= exact)
            step = np.linalg.norm(np.diff(path, axis=0), axis=1)[:, None]
            spacing = np.broadcast_to(step / (2 * 8), exact.shape)  # 9 samples: 8 gaps
            assert np.all(steer - exact <= spacing * (1 + 1e-9) + 1e-9)
            if hasattr(solid.shape, "vertices"):
                convex = np.broadcast_to(solid.shape._convex, exact.shape)
                assert np.array_equal(steer[convex], exact[convex])
                crossed += int((steer[~convex] > exact[~convex]).sum())
    assert crossed >= 10  # the lower bound is really used, and really differs
