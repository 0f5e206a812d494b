"""The exact planar optimum (tangent visibility graph) on cases with a closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scene
from hypothesis import given
from hypothesis import strategies as st

from uavplan.planning import exact
from uavplan.planning.exact import planar_optimum, shortest_route
from uavplan.world.scenario import parse_scenario
from uavplan.world.spheres import spheres_clearance as polyline_clearance


def one_disc(d: float, r: float) -> float:
    """Start and goal at distance d either side of a disc of radius r: 2 tangents + arc."""
    return 2 * math.sqrt(d * d - r * r) + r * (math.pi - 2 * math.acos(r / d))


def test_no_disc_is_the_straight_line():
    route = shortest_route([1, 2], [4, 6], np.empty((0, 2)), np.empty(0))
    assert route.length == pytest.approx(5.0)
    assert route.arcs == 0


def test_a_disc_off_the_line_is_ignored():
    route = shortest_route([-10, 0], [10, 0], [[0, 8]], [5])
    assert route.length == pytest.approx(20.0)


@pytest.mark.parametrize(("d", "r"), [(10.0, 5.0), (10.0, 1.0), (30.0, 29.0)])
def test_one_disc_two_tangents_and_an_arc(d, r):
    route = shortest_route([-d, 0], [d, 0], [[0, 0]], [r])
    assert route.length == pytest.approx(one_disc(d, r), rel=1e-12)
    assert route.arcs == 1


def test_two_discs_outer_tangent_between_them():
    route = shortest_route([-20, 0], [20, 0], [[-5, 0], [5, 0]], [3, 3])
    tangent = math.sqrt(15**2 - 3**2)
    arc = 3 * (math.pi / 2 - math.acos(3 / 15))
    assert route.length == pytest.approx(2 * tangent + 2 * arc + 10, rel=1e-12)
    assert route.arcs == 2


def test_two_discs_inner_tangent_slalom():
    # discs above and below the line: the path crosses between them on an inner tangent
    route = shortest_route([-20, 0], [20, 0], [[-5, -2], [5, 2]], [3, 3])
    around_top = shortest_route([-20, 0], [20, 0], [[-5, -2]], [3])
    assert route.length > around_top.length  # the second disc costs something
    # closed form by symmetry: start tangent to disc 1 + arc + half the inner tangent, twice
    c1, r = np.array([-5.0, -2.0]), 3.0
    d0 = np.linalg.norm(c1 - [-20, 0])
    half_inner = math.sqrt(np.dot(c1, c1) - r * r)  # tangent from the midpoint (0, 0)
    to_start = math.atan2(2.0, -15.0) - math.acos(r / d0)  # upper tangent points on disc 1
    to_mid = math.atan2(2.0, 5.0) + math.acos(r / math.sqrt(29.0))
    arc = r * abs(to_start - to_mid)
    assert route.length == pytest.approx(2 * (math.sqrt(d0**2 - r * r) + arc + half_inner),
                                          rel=1e-9)


def test_overlapping_discs_are_passed_as_one_obstacle():
    route = shortest_route([-20, 0], [20, 0], [[-2, 0], [2, 0]], [3, 3])
    # the union's hull: outer tangents at distance 3 from the axis
    assert route.length > one_disc(20, 3)
    assert route.length == pytest.approx(
        2 * math.sqrt(18**2 - 9) + 2 * 3 * (math.pi / 2 - math.acos(3 / 18)) + 4, rel=1e-12)


def test_walls_force_the_other_side_and_can_close_the_way():
    # the disc sits above the line, so the way below is shorter; a wall y >= -1 leaves
    # only the way above; walls at y <= 1 and y >= -1 leave none
    free = shortest_route([-10, 0], [10, 0], [[0, 0.5]], [5])
    above = shortest_route([-10, 0], [10, 0], [[0, 0.5]], [5], walls=[[0, -1, 1.0]])
    d = math.hypot(10, 0.5)
    assert free.length < above.length
    assert above.length == pytest.approx(
        2 * math.sqrt(d * d - 25) + 5 * (math.pi - 2 * math.acos(5 / d) + 2 * math.atan(0.05)),
        rel=1e-12)
    assert shortest_route([-10, 0], [10, 0], [[0, 0]], [5],
                          walls=[[0, 1, 1.0], [0, -1, 1.0]]) is None


def test_planar_scenario_optimum_and_its_polyline_clear_the_zones():
    s = parse_scenario(scene(bounds={"min": [0, 0, 10], "max": [100, 100, 10]},
                             start=[10, 50, 10], goal=[90, 50, 10],
                             nfz=[{"center": [50, 50, 16], "radius": 10}], clearance=2.0))
    route = planar_optimum(s, inflate=0.05)
    disc = math.sqrt(12.05**2 - 6**2)  # the sphere's cut through the plane z = 10
    assert route.length == pytest.approx(one_disc(40, disc), rel=1e-12)
    gap = polyline_clearance(route.points, s.nfz_centers, s.nfz_radii)
    assert 2.05 - 1e-9 <= gap < 2.06
    assert np.all(route.points[:, 2] == 10)
    assert np.allclose(route.points[[0, -1]], [s.start, s.goal])


def test_walked_segment_check_matches_every_pair(monkeypatch):
    """The grid-walked blocking test (many discs) finds the same routes as testing every
    segment against every disc (few discs), on random fields with and without walls."""
    rng = np.random.default_rng(11)
    start, goal = np.array([1.0, 1.0]), np.array([99.0, 99.0])
    walls = [[1, 0, 100], [-1, 0, 0], [0, 1, 100], [0, -1, 0]]
    cases = []
    for trial in range(40):
        n = int(rng.integers(5, 90))
        centers, radii = rng.uniform(0, 100, (n, 2)), rng.uniform(0.5, 12, n)
        clear = ((np.hypot(*(centers - start).T) > radii)
                 & (np.hypot(*(centers - goal).T) > radii))
        cases.append((centers[clear], radii[clear], walls if trial % 2 else None))
    dense = [shortest_route(start, goal, c, r, w) for c, r, w in cases]
    monkeypatch.setattr(exact, "_DENSE_PAIRS", 0)
    walked = [shortest_route(start, goal, c, r, w) for c, r, w in cases]
    assert sum(route is None for route in dense) < len(cases)
    for a, b in zip(dense, walked, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            assert b.length == pytest.approx(a.length, abs=1e-9)


@given(st.lists(st.floats(0.0, 1e6), min_size=1, max_size=50))
def test_the_corridor_median_is_numpys_to_the_bit(radii):
    """exact._median stands in for np.median (which imports numpy.ma): the same float."""
    values = np.array(radii)
    assert exact._median(values) == float(np.median(values))
