"""The pruned swarm cost equals the brute-force definition, with and without the zone grid."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan.planning.cost import SwarmCost, segment_squared_distances


def _brute_force(cost: SwarmCost, paths: np.ndarray) -> np.ndarray:
    """Eqs. 3-6 as in cost.py's docstring, every segment against every zone."""
    out = []
    extent = np.maximum(cost.bounds_max - cost.bounds_min, 1.0)
    for path in paths:
        length = np.sqrt((np.diff(path, axis=0) ** 2).sum(axis=1)).sum()
        dist = np.sqrt(segment_squared_distances(path[:-1], path[1:], cost.centers))
        depth = np.maximum(0.0, 1.0 - dist / cost.radii).sum()
        outside = np.maximum(cost.bounds_min - path, 0) + np.maximum(path - cost.bounds_max, 0)
        out.append(length + cost.scale * (depth + (outside / extent).sum()))
    return np.array(out)


def _scene(rng, zones: int, side: float) -> tuple[SwarmCost, np.ndarray]:
    centers = np.column_stack([rng.uniform(-0.1 * side, 1.1 * side, (zones, 2)),
                               rng.uniform(0, 100, zones)])
    cost = SwarmCost(centers=centers, radii=rng.uniform(0.005, 0.03, zones) * side,
                     bounds_min=np.zeros(3), bounds_max=np.array([side, side, 100.0]), scale=3.0)
    steps = rng.normal(0, side / 40, (25, 60, 3)) * [1, 1, 0.05]
    steps[:, ::17] *= 8  # a few long segments take the all-zones path
    paths = np.cumsum(steps, axis=1) + rng.uniform(0, side, (25, 1, 3)) * [1, 1, 0.5]
    return cost, paths


@pytest.mark.parametrize(("zones", "gridded"), [(0, False), (12, False), (40, False),
                                                (400, True), (1500, True)])
def test_pruned_cost_is_exact(zones, gridded):
    rng = np.random.default_rng(zones)
    cost, paths = _scene(rng, zones, side=2000.0)
    assert (cost._grid is not None) == gridded
    assert np.allclose(cost(paths), _brute_force(cost, paths), rtol=1e-12, atol=1e-9)


def test_a_segment_grazing_a_zone_is_found():
    # One zone, the segment passes 0.5 m inside its 10 m surface, midpoint far from it.
    cost = SwarmCost(centers=np.array([[0.0, 9.5, 0.0]]), radii=np.array([10.0]),
                     bounds_min=np.full(3, -500.0), bounds_max=np.full(3, 500.0), scale=1.0)
    path = np.array([[[-200.0, 0.0, 0.0], [0.0, 0.0, 0.0], [200.0, 0.0, 0.0]]])
    assert cost(path) == pytest.approx([400.0 + 2 * 0.05])


@pytest.mark.parametrize("planar", [False, True])
def test_pruned_cost_is_exact_for_a_dense_cluster(planar):
    """2,000 zones packed into a 30 m cube (or a plane): cells list many zones, segments
    of every length use every grid level."""
    rng = np.random.default_rng(7)
    top = 0.0 if planar else 100.0
    centers = rng.uniform([480, 480, 0], [510, 510, 30], (2000, 3))
    if planar:
        centers[:, 2] = rng.uniform(-1, 1, 2000)
    cost = SwarmCost(centers=centers, radii=rng.uniform(0.05, 1.5, 2000),
                     bounds_min=np.zeros(3), bounds_max=np.array([1000.0, 1000.0, top]),
                     scale=3.0)
    assert len(cost._grids) >= 3
    steps = rng.normal(0, 1.0, (30, 80, 3)) * rng.choice([0.3, 1, 4, 30], (30, 80, 1))
    paths = np.cumsum(steps, axis=1) + [470.0, 470.0, 0.0]
    if planar:
        paths[..., 2] = 0.0
    assert np.allclose(cost(paths), _brute_force(cost, paths), rtol=1e-12, atol=1e-9)
