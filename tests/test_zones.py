"""Cylinders and polygon prisms (issue 11): exact distances against shapely (GEOS), the
scenario's validation of every bad zone, and planning, export, fence and check with
mixed shapes, round-tripped through MAVSDK's importer."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from conftest import scene
from pymavlink.dialects.v20 import common as mavlink

from uavplan import parse_scenario
from uavplan.cli import main
from uavplan.core.errors import ScenarioError
from uavplan.mission.export import export_mission
from uavplan.mission.formats import read_mission, write_mission
from uavplan.mission.safety import flown_route
from uavplan.mission.settings import ExportSettings
from uavplan.planning.planner import plan
from uavplan.world.geodesy import geodetic2local
from uavplan.world.solids import Cylinders, Prisms
from uavplan.world.spheres import Spheres
from uavplan.world.zones import Zones

RNG_SEED = 11


def _star(rng, n, low, high):
    """A random simple polygon: vertices at sorted angles around the origin."""
    angle = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    radius = rng.uniform(low, high, n)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])


def _oracle(a, b, footprint, floor, ceiling, samples=4001):
    """Distance from segment a->b to footprint x [floor, ceiling], sampled densely with
    shapely's plan-view distances: exact to within half the sample spacing (1-Lipschitz)."""
    t = np.linspace(0.0, 1.0, samples)[:, None]
    p = a + t * (b - a)
    plan_view = shapely.distance(shapely.points(p[:, :2]), footprint)
    height = np.maximum(np.maximum(floor - p[:, 2], p[:, 2] - ceiling), 0.0)
    return float(np.hypot(plan_view, height).min()), float(np.linalg.norm(b - a)) / (samples - 1)


def test_zones_hold_the_kinds_given_and_make_the_others_on_demand():
    """A :class:`Zones` keeps its sets in sphere, cylinder, prism order whatever order they
    come in, answers per zone in the scenario's order, and makes empty sets of the kinds
    it was not given; two sets of one kind are refused."""
    spheres = Spheres(np.array([1]), np.array([[0.0, 0.0, 5.0]]), np.array([2.0]))
    cylinders = Cylinders(np.array([0]), np.array([[10.0, 0.0]]), np.array([3.0]),
                          np.array([0.0]), np.array([20.0]))
    zones = Zones(cylinders, spheres)
    assert [s.kind for s in zones.shapes] == ["sphere", "cylinder"]
    assert list(zones.kind) == ["cylinder", "sphere"]
    assert np.allclose(zones.clearance([[10.0, 10.0, 5.0]], [[0.0, 10.0, 5.0]]), [[7.0, 8.0]])
    assert len(zones.prisms.index) == 0 and not zones.only_spheres
    alone = Zones(Spheres(np.array([0]), spheres.centers, spheres.radii))
    assert alone.only_spheres and len(alone.cylinders.index) == 0 and list(alone.kind) == ["sphere"]
    with pytest.raises(ValueError, match="one shape set per kind"):
        Zones(spheres, spheres)


def test_prism_and_cylinder_distances_match_shapely():
    rng = np.random.default_rng(RNG_SEED)
    polygons = [_star(rng, int(rng.integers(3, 14)), 4, 30) + rng.uniform(-40, 40, 2)
                for _ in range(8)]
    floors = rng.uniform(0, 20, 8)
    ceilings = floors + rng.uniform(3, 40, 8)
    ceilings[::3] = np.inf
    prisms = Prisms.from_polygons(np.arange(8), polygons, floors, ceilings)
    centers, radii = rng.uniform(-40, 40, (8, 2)), rng.uniform(2, 25, 8)
    cylinders = Cylinders(np.arange(8), centers, radii, floors, ceilings)
    a = rng.uniform([-80, -80, -10], [80, 80, 70], (36, 3))
    b = a + rng.normal(0, 25, (36, 3))
    b[::7, 2] = a[::7, 2]  # level legs
    b[::11] = a[::11]  # points
    ours_p, ours_c = prisms.clearance(a, b), cylinders.clearance(a, b)
    for j in range(8):
        # shapely's circle is a 1024-gon inside the disc: up to 5e-6 r farther
        footprints = (shapely.Polygon(polygons[j]),
                      shapely.Point(centers[j]).buffer(radii[j], 256))
        for i in range(len(a)):
            for ours, footprint, polygon_error in zip(
                    (ours_p[i, j], ours_c[i, j]), footprints, (0.0, 5e-6 * radii[j]),
                    strict=True):
                ref, step = _oracle(a[i], b[i], footprint, floors[j], ceilings[j], 1501)
                assert max(ours, 0.0) <= ref + 1e-9 + polygon_error  # never above the truth
                assert max(ours, 0.0) >= ref - step - polygon_error - 1e-9
                assert (ours < 0) <= (ref == 0.0)  # negative only when it enters


def test_level_legs_between_floor_and_ceiling_are_shapely_exact():
    """Between floor and ceiling the distance is shapely's exact LineString-Polygon one."""
    rng = np.random.default_rng(RNG_SEED + 1)
    polygon = _star(rng, 20, 10, 40)
    prisms = Prisms.from_polygons([0], [polygon], [0.0], [50.0])
    a = np.column_stack([rng.uniform(-70, 70, (200, 2)), np.full(200, 25.0)])
    b = np.column_stack([rng.uniform(-70, 70, (200, 2)), np.full(200, 25.0)])
    ours = prisms.clearance(a, b)[:, 0]
    lines = shapely.linestrings(np.stack([a[:, :2], b[:, :2]], axis=1))
    ref = shapely.distance(lines, shapely.Polygon(polygon))
    np.testing.assert_allclose(np.maximum(ours, 0.0), ref, atol=1e-9)


def test_polygon_validity_agrees_with_shapely():
    rng = np.random.default_rng(RNG_SEED + 2)
    verdicts = set()
    for _ in range(150):
        vertices = np.round(rng.uniform(0, 10, (int(rng.integers(3, 8)), 2)), 0)
        zone = {"shape": "prism", "polygon": vertices.tolist(), "ceiling": 30}
        ring = shapely.LinearRing(vertices)
        distinct = len(np.unique(vertices, axis=0)) == len(vertices)
        simple = distinct and ring.is_simple and shapely.Polygon(vertices).area > 0
        try:
            parse_scenario(scene(nfz=[zone], start=[95, 95, 10], goal=[90, 99, 20]))
            accepted = True
        except ScenarioError as err:
            accepted = False
            assert "nfz[0].polygon" in str(err)
        if distinct:
            assert accepted == simple, vertices.tolist()
            verdicts.add(accepted)
    assert verdicts == {True, False}


@pytest.mark.parametrize(("zone", "fragment"), [
    ({"shape": "prism", "polygon": [[0, 0], [10, 10], [10, 0], [0, 10]]},
     "nfz[0].polygon: the polygon intersects itself"),
    ({"shape": "prism", "polygon": [[0, 0], [10, 0], [0, 0]]},
     "nfz[0].polygon: a polygon needs at least 3 distinct vertices (got 2)"),
    ({"shape": "prism", "polygon": [[0, 0], [5, 5], [10, 10]]}, "nfz[0].polygon: the polygon"),
    ({"shape": "prism", "polygon": [[0, 0], [10, 0], [0, 10]], "floor": 20, "ceiling": 20},
     "nfz[0].ceiling: must be above the floor"),
    ({"shape": "cylinder", "center": [50, 50], "radius": 5, "floor": 30, "ceiling": 10},
     "nfz[0].ceiling: must be above the floor"),
    ({"shape": "cylinder", "center": [50, 50], "radius": 0}, "nfz[0].radius: must be > 0"),
    ({"shape": "cylinder", "center": [50, 50, 3], "radius": 4}, "nfz[0].center"),
    ({"shape": "cylinder", "center": [50, 50], "radius": 4, "height": 3}, "nfz[0].height"),
    ({"shape": "cone", "center": [50, 50], "radius": 4}, "nfz[0].shape: unknown shape"),
    ({"shape": "prism", "polygon": "square"}, "nfz[0].polygon: expected a list"),
    ({"shape": "prism", "polygon": [[0, 0], [1, 0], [0, 1]], "ceiling": "high"},
     "nfz[0].ceiling"),
])
def test_bad_zones_exit_2_with_one_line_naming_the_zone(write_scene, zone, fragment):
    path = write_scene(scene(nfz=[zone]))
    result = CliRunner().invoke(main, ["plan", str(path), "-o", str(path.with_suffix(".out.json"))])
    assert result.exit_code == 2, result.output
    message = result.stderr.strip()
    assert "\n" not in message and fragment in message, message
    assert not path.with_suffix(".out.json").exists()


def test_nan_in_a_zone_is_refused(write_scene):
    text = json.dumps(scene(nfz=[{"shape": "cylinder", "center": [50, 50], "radius": 4,
                                  "ceiling": 1.5}])).replace("1.5", "NaN")
    result = CliRunner().invoke(main, ["plan", str(write_scene(text)), "-o", "x.json"])
    assert result.exit_code == 2 and "nfz[0].ceiling" in result.stderr


def test_start_inside_a_prism_plus_clearance_is_refused():
    zone = {"shape": "prism", "polygon": [[0, 0], [20, 0], [20, 20], [0, 20]], "ceiling": 9.5}
    with pytest.raises(ScenarioError, match=r"start: \[5, 5, 10\] is inside nfz\[0\] \(prism"):
        parse_scenario(scene(nfz=[zone]))
    parse_scenario(scene(nfz=[{**zone, "ceiling": 8.9}]))  # 1.1 m below: clear of 1 m


MIXED = scene(
    bounds={"min": [0, 0, 0], "max": [200, 200, 60]}, start=[10, 10, 10], goal=[190, 185, 20],
    nfz=[
        {"shape": "cylinder", "center": [100, 100], "radius": 30, "ceiling": 70},
        {"shape": "prism", "polygon": [[40, 120], [80, 120], [80, 170], [40, 170], [40, 120]],
         "ceiling": 45},
        {"shape": "prism", "polygon": [[150, 60], [120, 20], [180, 30]], "floor": 5},
        {"center": [150, 150, 20], "radius": 15},
        {"shape": "cylinder", "center": [60, 40], "radius": 8, "floor": 0, "ceiling": 12},
    ],
    clearance=2.0, planner={"particles": 60, "iterations": 60, "seed": 3},
)


@pytest.fixture(scope="module")
def mixed_mission():
    s = parse_scenario(MIXED)
    result = plan(s, algorithm="npso")
    assert result.feasible
    exported = export_mission(result.path, s, ExportSettings(firmware="px4"), geofence=True)
    return s, exported


def test_mixed_shapes_plan_export_and_pass_an_independent_check(mixed_mission):
    s, exported = mixed_mission
    route = flown_route(exported.mission, s)
    need = s.clearance  # every flown leg, judged by shapely on the dense samples
    for zone in MIXED["nfz"]:
        kind = zone.get("shape", "sphere")
        if kind == "sphere":
            c, r = np.array(zone["center"]), zone["radius"]
            t = np.linspace(0, 1, 2001)[:, None]
            for a, b in zip(route.points[:-1], route.points[1:], strict=True):
                assert np.linalg.norm(a + t * (b - a) - c, axis=1).min() - r >= need
            continue
        footprint = (shapely.Polygon(zone["polygon"]) if kind == "prism"
                     else shapely.Point(zone["center"]).buffer(zone["radius"], 256))
        for a, b in zip(route.points[:-1], route.points[1:], strict=True):
            ref, step = _oracle(a, b, footprint, zone.get("floor", 0.0),
                                zone.get("ceiling", np.inf), samples=2001)
            assert ref + step >= need


def test_fence_round_trips_through_the_plan_file_and_mavsdk(mixed_mission, tmp_path, importers):
    s, exported = mixed_mission
    mission = exported.mission
    fenced = set(range(s.nfz_count)) - set(exported.fence_skipped)
    assert fenced, "some zone no leg flies over or under"
    path = tmp_path / "mixed.plan"
    write_mission(path, mission, s)
    fence = json.loads(path.read_text())["geoFence"]
    prisms = [i for i in fenced if s.zones.kind[i] == "prism"]
    circles = [i for i in fenced if s.zones.kind[i] != "prism"]
    assert len(fence["polygons"]) == len(prisms) and len(fence["circles"]) == len(circles)
    assert all(p["inclusion"] is False for p in fence["polygons"] + fence["circles"])
    for polygon, zone in zip(fence["polygons"], prisms, strict=True):  # back to local x, y
        lat_lon = np.array(polygon["polygon"])
        local = geodetic2local(np.column_stack([lat_lon, np.full(len(lat_lon), 488.0)]),
                               s.origin)
        assert shapely.Polygon(local[:, :2]).equals_exact(
            shapely.Polygon(s.zones.to_dicts()[zone]["polygon"]), 0.02)
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    counts = [item.param1 for item in mission.fence if item.command == vertex]
    sizes = [len(s.zones.to_dicts()[zone]["polygon"]) for zone in prisms]
    assert counts == [float(n) for n in sizes for _ in range(n)]  # param1 = vertex count
    assert read_mission(path).fence == mission.fence
    imported = importers["px4"].import_qgroundcontrol_mission(str(path))
    theirs = imported.geofence_items
    assert [(i.command, i.x, i.y, i.param1) for i in theirs] == [
        (i.command, i.x, i.y, float(np.float32(i.param1))) for i in mission.fence]


def test_check_judges_every_shape(mixed_mission, tmp_path, write_scene):
    s, exported = mixed_mission
    path = tmp_path / "mixed.plan"
    write_mission(path, exported.mission, s)
    scenario = write_scene(MIXED)
    ok = CliRunner().invoke(main, ["check", str(path), str(scenario), "--track-margin", "0"])
    assert ok.exit_code == 0, ok.output
    # The same legs against a prism laid across the route: every crossing leg is named.
    blocked = dict(MIXED, nfz=[*MIXED["nfz"], {"shape": "prism", "polygon": [
        [0, 95], [200, 95], [200, 105], [0, 105]], "floor": 0, "ceiling": 200}])
    blocked["start"], blocked["goal"] = MIXED["start"], MIXED["goal"]
    bad = CliRunner().invoke(main, ["check", str(path), str(write_scene(blocked, "b.json")),
                                    "--track-margin", "0"])
    assert bad.exit_code == 4 and "nfz[5]" in bad.output + bad.stderr


def test_geojson_shows_true_footprints_and_limits(mixed_mission, tmp_path):
    s, exported = mixed_mission
    path = tmp_path / "mixed.geojson"
    write_mission(path, exported.mission, s)
    zones = [f for f in json.loads(path.read_text())["features"]
             if f["properties"]["kind"] == "nfz"]
    assert [z["properties"]["shape"] for z in zones] == list(s.zones.kind)
    triangle = zones[2]
    assert len(triangle["geometry"]["coordinates"][0]) == 4  # 3 vertices, closed
    assert triangle["properties"]["bottom_m_above_origin"] == 5.0
    assert triangle["properties"]["top_m_above_origin"] is None  # no ceiling
    assert zones[0]["properties"]["top_m_above_origin"] == 70.0


def test_polyline_clearance_is_the_least_exact_leg_clearance():
    """The pruned polyline clearance (planner feasibility) equals the brute-force minimum."""
    s = parse_scenario(MIXED)
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(5):
        points = np.cumsum(rng.normal(0, 6, (300, 3)), axis=0) + [100, 100, 30]
        brute = float(s.zones.clearance(points[:-1], points[1:]).min())
        assert s.zones.polyline_clearance(points, near=0.5) == pytest.approx(brute, abs=1e-12)


def _random_mixed_scene(seed: int) -> dict:
    """A seeded 300 m scene with spheres, cylinders and prisms (some low enough to overfly)."""
    rng = np.random.default_rng([RNG_SEED, seed])
    start, goal = [10.0, 10.0, 10.0], [290.0, 280.0, 25.0]
    zones = []
    while len(zones) < 12:
        c = rng.uniform(40, 260, 2)
        r = float(rng.uniform(8, 30))
        if min(np.hypot(*(c - start[:2])), np.hypot(*(c - goal[:2]))) < r + 15:
            continue
        top = float(rng.uniform(15, 90))
        kind = len(zones) % 3
        if kind == 0:
            zones.append({"center": [*c.tolist(), float(rng.uniform(5, 50))], "radius": r})
        elif kind == 1:
            zones.append({"shape": "cylinder", "center": c.tolist(), "radius": r, "ceiling": top})
        else:
            zones.append({"shape": "prism", "polygon": (c + _star(rng, 9, 0.5 * r, r)).tolist(),
                          "floor": float(rng.uniform(0, 5)), "ceiling": top})
    return scene(bounds={"min": [0, 0, 0], "max": [300, 300, 70]}, start=start, goal=goal,
                 nfz=zones, clearance=1.5, planner={"particles": 40, "iterations": 40,
                                                    "seed": seed})


def test_feasible_mixed_plans_export_and_every_leg_passes_shapely():
    """feasible => exported (no exit 4) => every flown leg clears every solid by the
    clearance, judged by shapely on dense samples (issue 11's 0-unsafe-legs goal)."""
    exported_count = 0
    for seed in range(6):
        data = _random_mixed_scene(seed)
        s = parse_scenario(data)
        result = plan(s, algorithm="npso")
        if not result.feasible:
            continue
        mission = export_mission(result.path, s, ExportSettings()).mission
        exported_count += 1
        route = flown_route(mission, s).points
        for zone in data["nfz"]:
            kind = zone.get("shape", "sphere")
            for a, b in zip(route[:-1], route[1:], strict=True):
                if kind == "sphere":
                    t = np.linspace(0, 1, 1001)[:, None]
                    gap = np.linalg.norm(a + t * (b - a) - zone["center"], axis=1).min()
                    assert gap - zone["radius"] >= s.clearance - 1e-6
                    continue
                footprint = (shapely.Polygon(zone["polygon"]) if kind == "prism" else
                             shapely.Point(zone["center"]).buffer(zone["radius"], 256))
                ref, step = _oracle(a, b, footprint, zone.get("floor", 0.0),
                                    zone.get("ceiling", np.inf), samples=1001)
                assert ref + step >= s.clearance - 1e-6
    assert exported_count >= 5  # all 6 seeds here; one may differ by platform rounding


def test_prisms_of_very_different_sizes_are_grouped_without_changing_a_distance():
    rng = np.random.default_rng(RNG_SEED + 4)
    polygons = [_star(rng, 3, 5, 10), _star(rng, 300, 20, 30) + 50, _star(rng, 6, 5, 9) - 40]
    together = Prisms.from_polygons(np.arange(3), polygons, [0.0, 5.0, 0.0], [20.0, 40.0, np.inf])
    assert [len(g.counts) for g in together.groups()] == [1, 1, 1]
    assert [g.vertices.shape[1] for g in together.groups()] == [3, 6, 300]
    a = rng.uniform(-80, 100, (50, 3))
    b = a + rng.normal(0, 30, (50, 3))
    mixed = together.clearance(a, b)
    for j, polygon in enumerate(polygons):
        alone = Prisms.from_polygons([0], [polygon], [together.floors[j]], [together.ceilings[j]])
        np.testing.assert_array_equal(mixed[:, j], alone.clearance(a, b)[:, 0])
