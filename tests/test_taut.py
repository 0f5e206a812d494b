"""Pulling routes taut (uavplan/planning/taut.py): never longer, never closer than asked to any
zone (exact distances, and an independent sampled check with shapely), same ends,
inside the bounds; and it takes back the room a prism's covering circle kept."""

from __future__ import annotations

import numpy as np
import shapely
from conftest import scene
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan import parse_scenario
from uavplan.planning import taut
from uavplan.planning.columns import Columns
from uavplan.planning.cruise import cruise_route
from uavplan.planning.planner import plan
from uavplan.planning.taut import tighten

CORNERS = np.array([[40, 30], [65, 35], [60, 70], [35, 60]], float)
# the quadrilateral with 3 more vertices on each edge, pushed 0.2 m out: 16 vertices, so
# the route search covers it by a circle (uavplan.planning.columns.EXACT_VERTICES)
QUAD = [list(p + 0.2 * np.array([q[1] - p[1], p[0] - q[0]]) / np.hypot(*(q - p)) * (k > 0)
             + k / 4 * (q - p))
        for p, q in zip(CORNERS, np.roll(CORNERS, -1, axis=0), strict=True) for k in range(4)]


def _length(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _sampled_clearance(p: np.ndarray, data: dict) -> float:
    """Lower bound on the polyline's 3D distance to the scene's prisms and cylinders:
    shapely plan-view distances at <= 2 cm samples, minus half the spacing."""
    pieces = [np.linspace(a, b, max(2, int(np.ceil(np.linalg.norm(b - a) / 0.02)) + 1))
              for a, b in zip(p[:-1], p[1:], strict=True)]
    q = np.vstack(pieces)
    best = np.inf
    for zone in data["nfz"]:
        floor, ceiling = zone.get("floor", 0.0), zone.get("ceiling", np.inf)
        if zone["shape"] == "prism":
            plan_view = shapely.distance(shapely.points(q[:, :2]), shapely.Polygon(zone["polygon"]))
        else:
            plan_view = np.maximum(np.hypot(*(q[:, :2] - zone["center"]).T) - zone["radius"], 0)
        height = np.maximum(np.maximum(floor - q[:, 2], q[:, 2] - ceiling), 0.0)
        best = min(best, float(np.hypot(plan_view, height).min()))
    return best - 0.01


@settings(max_examples=10, derandomize=True, deadline=None, database=None)
@given(st.integers(0, 10_000))
def test_tightened_routes_are_no_longer_and_keep_the_clearance(seed):
    rng = np.random.default_rng(seed)
    nfz = []
    for k in range(int(rng.integers(1, 7))):
        center = rng.uniform(25, 75, 2)
        top = float(rng.uniform(15, 45))
        if k % 2:
            angle = (np.arange(6) + rng.uniform(0, 0.8, 6)) * np.pi / 3
            polygon = center + rng.uniform(4, 12, (6, 1)) * np.column_stack(
                [np.cos(angle), np.sin(angle)])
            nfz.append({"shape": "prism", "polygon": polygon.tolist(), "ceiling": top})
        else:
            nfz.append({"shape": "cylinder", "center": center.tolist(),
                        "radius": float(rng.uniform(3, 12)), "ceiling": top})
    data = scene(nfz=nfz, clearance=float(rng.uniform(0.5, 2.0)))
    s = parse_scenario(data)
    need = s.clearance + 0.02
    route = cruise_route(s, Columns.of(s.zones), s.clearance + 0.05)
    if route.points is None:
        return
    taut = tighten(route.points, s.zones, need, s.bounds_min, s.bounds_max)
    assert np.array_equal(taut[0], s.start) and np.array_equal(taut[-1], s.goal)
    assert _length(taut) <= _length(route.points) + 1e-9
    assert s.zones.polyline_clearance(taut) >= need
    assert np.all(taut >= s.bounds_min) and np.all(taut <= s.bounds_max)
    assert _sampled_clearance(taut, data) >= s.clearance


def test_it_takes_back_the_room_of_a_prisms_covering_circle():
    data = scene(nfz=[{"shape": "prism", "polygon": QUAD, "ceiling": 40}],
                 bounds={"min": [0, 0, 0], "max": [100, 100, 40]},
                 start=[5, 5, 10], goal=[95, 90, 10])
    s = parse_scenario(data)
    route = cruise_route(s, Columns.of(s.zones), s.clearance + 0.05)
    taut = tighten(route.points, s.zones, s.clearance + 0.02, s.bounds_min, s.bounds_max)
    # around the corner (65, 35) at the clearance: 129.7 m through the corner itself
    corner = np.hypot(60, 30) + np.hypot(30, 55)
    assert _length(taut) < _length(route.points) - 1.0
    assert corner < _length(taut) < corner + 1.0
    assert plan(s).length <= _length(taut) + 1e-5  # its output: the route at 0.5 m samples


def test_the_hull_keeps_fewer_zones_and_the_same_route(monkeypatch):
    """Above :data:`taut.HULL_ZONES` zones near the route's bounding box, the convex hull
    refines the selection; a diagonal route through 150 cylinders is tightened the same
    whether the hull refines it or every box near the bounding box is kept."""
    rng = np.random.default_rng(7)
    nfz = [{"shape": "cylinder", "center": c.tolist(), "radius": 2.0, "ceiling": 30.0}
           for c in rng.uniform(5, 195, (150, 2))
           if np.hypot(*(c - 10)) > 8 and np.hypot(*(c - 190)) > 8]
    data = scene(nfz=nfz, clearance=1.0, start=[10, 10, 10], goal=[190, 190, 10],
                 bounds={"min": [0, 0, 0], "max": [200, 200, 40]})
    s = parse_scenario(data)
    route = cruise_route(s, Columns.of(s.zones), s.clearance + 0.05)
    assert route.points is not None
    kept = taut._near(route.points, s.zones, s.clearance).count
    assert len(nfz) > taut.HULL_ZONES and kept < len(nfz)
    refined = tighten(route.points, s.zones, s.clearance, s.bounds_min, s.bounds_max)
    monkeypatch.setattr(taut, "HULL_ZONES", len(nfz))
    assert taut._near(route.points, s.zones, s.clearance).count > kept
    boxes_only = tighten(route.points, s.zones, s.clearance, s.bounds_min, s.bounds_max)
    assert np.array_equal(refined, boxes_only)
