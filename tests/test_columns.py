"""Zones in plan view (uavplan/planning/columns.py) and routes over altitude profiles
(uavplan/planning/cruise.py): the prism covers hold their polygons (shapely decides), a point
outside every disc for its band clears every zone (exact 3D distances decide), the
discs are tight for cylinders and spheres, and profile routes keep the clearance, climb
no steeper than the profile's slope and are found among thousands of zones."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import scene
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan import parse_scenario
from uavplan.planning.columns import EXACT_VERTICES, Columns
from uavplan.planning.cruise import CLIMB_SLOPE, cruise_levels, cruise_route
from uavplan.planning.planner import plan


def _polygon(rng, kind: str) -> np.ndarray:
    if kind == "star":
        n = int(rng.integers(3, 40))
        angle = (np.arange(n) + rng.uniform(0, 0.9, n)) * 2 * np.pi / n  # gaps < pi: simple
        reach = rng.uniform(3, 30, len(angle))
        return np.column_stack([reach * np.cos(angle), reach * np.sin(angle)])
    length, width, turn = rng.uniform(50, 400), rng.uniform(2, 20), rng.uniform(0, np.pi)
    x = np.linspace(0, length, 8)  # long sides of 7 edges each: more than EXACT_VERTICES
    bulge = 0.1 * width * np.sin(np.pi * x / length)  # slightly convex: no collinear edges
    corners = np.vstack([np.column_stack([x, -bulge]),
                         np.column_stack([x[::-1], width + bulge[::-1]])]) - [length / 2, 0]
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    return corners @ rotation.T


def _zones(rng, count: int = 12):
    nfz = []
    for k in range(count):
        center = rng.uniform(-200, 200, 2)
        floor, top = rng.uniform(0, 20), rng.uniform(25, 90)
        if k % 3 == 0:
            nfz.append({"center": [*center, rng.uniform(0, 60)], "radius": rng.uniform(2, 25)})
        elif k % 3 == 1:
            nfz.append({"shape": "cylinder", "center": center.tolist(),
                        "radius": rng.uniform(2, 25), "floor": floor, "ceiling": top})
        else:
            kind = "star" if k % 2 else "thin"
            nfz.append({"shape": "prism", "polygon": (_polygon(rng, kind) + center).tolist(),
                        "floor": floor, "ceiling": top})
    data = scene(bounds={"min": [-300, -300, 0], "max": [300, 300, 100]},
                 start=[-290, -290, 5], goal=[290, 290, 5], nfz=nfz)
    return parse_scenario(data)


def test_prism_covers_hold_every_point_of_their_polygon():
    rng = np.random.default_rng(3)
    s = parse_scenario(scene(nfz=[{"shape": "prism", "polygon": _polygon(rng, kind).tolist()}
                                  for kind in ["star", "thin"] * 15],
                             bounds={"min": [-500, -500, 0], "max": [500, 500, 40]},
                             start=[-490, -490, 10], goal=[490, 490, 10]))
    columns = Columns.of(s.zones)
    assert columns.covered and len(columns.radii) > 30  # thin ones are sliced
    prisms = s.zones.prisms
    for row in np.flatnonzero(prisms.counts > EXACT_VERTICES):  # the others: exact
        polygon = shapely.Polygon(prisms.vertices[row, :prisms.counts[row]])
        low, high = np.array(polygon.bounds[:2]), np.array(polygon.bounds[2:])
        points = rng.uniform(low, high, (4000, 2))
        points = np.vstack([points[shapely.contains_xy(polygon, *points.T)],
                            shapely.get_coordinates(polygon.exterior.segmentize(0.5))])
        mine = columns.owner == prisms.index[row]
        gap = np.hypot(*(points[:, None] - columns.centers[mine][None]).transpose(2, 0, 1))
        assert np.all((gap <= columns.radii[mine]).any(axis=1))
        # a thin rectangle's slices waste little: circles' area <= 3x the polygon's
        if prisms.counts[row] == 16:
            assert math.pi * (columns.radii[mine] ** 2).sum() <= 3.0 * polygon.area


@settings(max_examples=30, derandomize=True, deadline=None, database=None)
@given(st.integers(0, 10_000), st.floats(0.0, 3.0), st.floats(-10.0, 100.0), st.floats(0.0, 30.0))
def test_a_point_outside_its_bands_discs_clears_every_zone(seed, clearance, low, thick):
    rng = np.random.default_rng(seed)
    s = _zones(rng)
    columns = Columns.of(s.zones)
    centers, radii, polygons = columns.discs(clearance, low, low + thick)
    xy = rng.uniform(-300, 300, (3000, 2))
    outside = np.all(np.hypot(*(xy[:, None] - centers[None]).transpose(2, 0, 1)) >= radii, axis=1)
    if polygons is not None:
        outside &= ~polygons.near(xy)
    p = np.column_stack([xy, rng.uniform(low, low + thick, len(xy))])[outside]
    assert len(p) > 100
    assert s.zones.clearance(p, p).min() >= clearance - 1e-9


def test_discs_are_tight_for_cylinders_and_spheres():
    s = parse_scenario(scene(nfz=[{"shape": "cylinder", "center": [50, 50], "radius": 10,
                                   "floor": 5, "ceiling": 20},
                                  {"center": [20, 70, 30], "radius": 6}]))
    columns = Columns.of(s.zones)
    # cylinder r 10 over z 5-20, sphere r 6 at z 30, clearance 2: by the band's height gap
    for band, cyl_r, sph_r in (((10, 12), 12.0, 0.0),
                               ((21, 25), 10 + math.sqrt(3), math.sqrt(39)),
                               ((30, 30), 0.0, 8.0), ((33, 35), 0.0, math.sqrt(55)),
                               ((0, 50), 12.0, 8.0)):
        centers, radii, _ = columns.discs(2.0, *band)
        found = dict(zip(map(tuple, centers.round(9)), radii, strict=True))
        assert found.get((50.0, 50.0), 0.0) == pytest.approx(cyl_r)
        assert found.get((20.0, 70.0), 0.0) == pytest.approx(sph_r)


def test_profile_routes_clear_the_zones_and_climb_at_most_the_slope():
    rng = np.random.default_rng(5)
    s = _zones(rng, 30)
    columns = Columns.of(s.zones)
    levels = [None, *cruise_levels(s, columns, s.clearance + 0.05)]
    routes = [cruise_route(s, columns, s.clearance + 0.05, level) for level in levels]
    assert len(levels) >= 3 and all(r is not None for r in routes)
    for route in routes:
        p = route.points
        assert np.array_equal(p[0], s.start) and np.array_equal(p[-1], s.goal)
        assert s.zones.polyline_clearance(p) >= s.clearance + 0.05 - 1e-9
        assert np.all(p >= s.bounds_min) and np.all(p <= s.bounds_max)
        run = np.hypot(*np.diff(p[:, :2], axis=0).T)
        rise = np.abs(np.diff(p[:, 2]))
        assert np.all(rise <= CLIMB_SLOPE * run + 1e-9)
        if route.cruise is not None:
            assert p[:, 2].max() <= route.cruise + 1e-9
        assert route.proven


def test_thousands_of_columns_route_in_a_corridor():
    rng = np.random.default_rng(9)
    side = 5000.0
    nfz = [{"shape": "cylinder", "center": rng.uniform(0, side, 2).tolist(),
            "radius": float(rng.uniform(5, 30)), "ceiling": float(rng.uniform(40, 200))}
           for _ in range(3000)]
    start, goal = np.array([50.0, 50.0, 30.0]), np.array([side - 50, side - 50, 30.0])
    nfz = [z for z in nfz if min(np.hypot(*(np.array(z["center"]) - p[:2])) for p in
                                 (start, goal)) > z["radius"] + 10]
    s = parse_scenario(scene(bounds={"min": [0, 0, 0], "max": [side, side, 150]},
                             start=start.tolist(), goal=goal.tolist(), nfz=nfz))
    columns = Columns.of(s.zones)
    route = cruise_route(s, columns, s.clearance + 0.05, None, max_discs=400)
    assert route is not None and route.proven and route.discs < 400
    assert s.zones.polyline_clearance(route.points) >= s.clearance + 0.05 - 1e-9
    result = plan(s)
    assert result.feasible and result.curve == "route"
    assert result.length <= route.length + 1e-6


def test_planar_cylinder_wall_is_said_to_leave_no_path():
    wall = [{"shape": "cylinder", "center": [x, 50], "radius": 8} for x in range(0, 101, 10)]
    s = parse_scenario(scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
                             start=[50, 10, 15], goal=[50, 90, 15], nfz=wall))
    result = plan(s)
    assert not result.feasible and "no feasible path exists" in result.reason


def test_planar_cylinders_route_is_shorter_than_the_swarms():
    nfz = [{"shape": "cylinder", "center": [50, 50], "radius": 12},
           {"shape": "cylinder", "center": [25, 30], "radius": 8, "ceiling": 40}]
    s = parse_scenario(scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
                             start=[5, 5, 15], goal=[95, 90, 15], nfz=nfz))
    result = plan(s)
    swarm = min((plan(s, algorithm="npso", seed=k) for k in (1, 2, 3)),
                key=lambda r: r.length if r.feasible else math.inf)
    assert result.feasible and result.length <= swarm.length


def _square(x0: float, y0: float, w: float, h: float) -> list:
    return [[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]]


@pytest.mark.parametrize("planar", [True, False])
def test_a_row_of_buildings_is_threaded_through_a_street_exactly(planar):
    # 16 m x 20 m blocks, 4 m streets, 1 m clearance: a covering circle would close them
    nfz = [{"shape": "prism", "polygon": _square(x, 40, 16, 20)} for x in range(-2, 100, 20)]
    bounds = ({"min": [0, 0, 10], "max": [100, 100, 10]} if planar
              else {"min": [0, 0, 0], "max": [100, 100, 40]})
    s = parse_scenario(scene(bounds=bounds, start=[50, 5, 10], goal=[50, 95, 10], nfz=nfz))
    result = plan(s)
    assert result.feasible and result.curve == "route"
    # through the street x in (54, 58), 1.02 m off the corners (54, 40) and (54, 60)
    leg = math.hypot(35.0, 4.0 + 1.02)  # from x = 50 to 1.02 m right of x = 54
    assert leg * 2 + 20 - 0.1 < result.length < leg * 2 + 20 + 0.05
    assert s.zones.polyline_clearance(result.path) >= s.clearance + 0.02


def test_a_planar_wall_of_buildings_is_said_to_leave_no_path():
    nfz = [{"shape": "prism", "polygon": _square(x, 40, 19, 20)} for x in range(-2, 100, 20)]
    s = parse_scenario(scene(bounds={"min": [0, 0, 10], "max": [100, 100, 10]},
                             start=[50, 5, 10], goal=[50, 95, 10], nfz=nfz))
    result = plan(s)
    assert not result.feasible and "no feasible path exists" in result.reason
