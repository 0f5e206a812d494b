"""Property (issue 11, "0 unsafe legs"): with mixed zone shapes, every mission the default
planner writes passes `uavplan check` and an independent shapely check of its legs.

Generated scenes, 3D and planar, hold spheres, vertical cylinders and prisms (star-shaped
and convex polygons, thin rotated rectangles, walls across the start-goal line), about
half of them on or near that line and some beside or under the start or goal, many with
ceilings under the top of the bounds (paths may fly over them) or floors above the
ground, clearance 0-2 m, up to 40 km from the origin. `plan` runs the default pipeline
(`auto`) from the command line for either firmware, with every end action, both file
formats and `--geofence`; a written mission must pass `check`, and its legs, read back
by tests/independent.py's own geodesy, must clear every zone by the clearance and by the
clearance + the firmware's track margin (what the exporter keeps, README "Track margin")
less the sampling and rounding slack; every exclusion fence must be a zone's footprint
that every leg keeps the track margin from in plan view. Exit 3 (no path) and exit 2 (a
zone blocks the climb or landing) are allowed and counted as hypothesis events; auto's
n-PSO fallback gets one run instead of four, so that exit 3 stays cheap. Hypothesis is
derandomised: every run draws the same 80 scenes, after 4 explicit ones (a wall to fly
over 40 km out, a blocked climb, a walled-off plane): 14-21 s on this machine's two
shared cores, 500 passed locally.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np
import shapely
from click.testing import CliRunner
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from independent import fence_gaps, file_legs, local, point_segment_distance

from uavplan.cli import main
from uavplan.planning import auto

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
TRACK_MARGIN = {"ardupilot": 1.5, "px4": 2.0}  # README "Track margin", the defaults
STEP = 0.02  # m, sample spacing along a leg for the vertical solids
SLACK = 0.03  # m below clearance + track margin: half a STEP, 1e-7 degree rounding, geodesy
FALLBACK_RESTARTS = 1  # auto's n-PSO runs (4 in uavplan): keeps exit 3 cheap


def _solid_distance(p: np.ndarray, zone: dict) -> np.ndarray:
    """3D distance (m) from points ``p`` (N, 3) to a cylinder or prism: the plan-view
    distance to the footprint (0 inside) combined with the height gap to [floor, ceiling]."""
    if zone["shape"] == "cylinder":  # exact disc, not shapely's inscribed buffer polygon
        c = np.array(zone["center"], float)
        plan_view = np.maximum(np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]) - zone["radius"], 0.0)
    else:
        plan_view = shapely.distance(shapely.points(p[:, :2]), shapely.Polygon(zone["polygon"]))
    floor, ceiling = zone.get("floor", 0.0), zone.get("ceiling", math.inf)
    height = np.maximum(np.maximum(floor - p[:, 2], p[:, 2] - ceiling), 0.0)
    return np.hypot(plan_view, height)


def _footprint_box(zone: dict) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box (low, high) around a vertical solid."""
    if zone["shape"] == "cylinder":
        c, r = np.array(zone["center"], float), zone["radius"]
        low, high = c - r, c + r
    else:
        vertices = np.array(zone["polygon"], float)
        low, high = vertices.min(axis=0), vertices.max(axis=0)
    return (np.array([*low, zone.get("floor", 0.0)]),
            np.array([*high, zone.get("ceiling", math.inf)]))


def _densify(legs: np.ndarray) -> np.ndarray:
    """Points along the polyline ``legs``, at most STEP apart on every leg, ends included."""
    parts = [legs[:1]]
    for a, b in zip(legs[:-1], legs[1:], strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / STEP))
        parts.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(parts)


def zone_clearances(legs: np.ndarray, zones: list[dict], near: float) -> list[float]:
    """A lower bound (m) on each zone's distance from the polyline ``legs``.

    Spheres: the exact point-segment distance. Cylinders and prisms: the least distance
    of the samples less half their spacing (the distance is 1-Lipschitz); samples whose
    distance to the solid's bounding box is ``near`` m or more keep that box distance
    (a lower bound too) instead of the exact one.
    """
    samples = None
    out = []
    for zone in zones:
        if zone.get("shape", "sphere") == "sphere":
            c = np.array(zone["center"], float)
            out.append(min(point_segment_distance(c, a, b) for a, b in
                           zip(legs[:-1], legs[1:], strict=True)) - zone["radius"])
            continue
        if samples is None:
            samples = _densify(legs)
        low, high = _footprint_box(zone)
        box = np.linalg.norm(np.maximum(np.maximum(low - samples, samples - high), 0.0), axis=1)
        close = box < near
        if np.any(close):
            box[close] = _solid_distance(samples[close], zone)
        out.append(float(box.min()) - 0.5 * STEP)
    return out


def _flies_over(legs: np.ndarray, zones: list[dict]) -> bool:
    """Whether a leg passes over or under some solid's footprint (inside it in plan view)."""
    line = shapely.LineString(legs[:, :2])
    for zone in zones:
        kind = zone.get("shape", "sphere")
        if kind == "prism":
            footprint = shapely.Polygon(zone["polygon"])
        elif kind == "cylinder":
            footprint = shapely.Point(zone["center"]).buffer(zone["radius"], 32)
        else:
            continue
        if line.intersects(footprint):
            return True
    return False


def _local_at(lat: float, lon: float, z: float) -> np.ndarray:
    """Local (x, y) of the geodetic vertical through (lat, lon), at any height ``z``: the
    scenario frame's x, y are those of the foot at the origin's altitude."""
    return local(lat, lon, ORIGIN["alt"] + z, ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"])[:2]


def _check_fence(doc: dict, legs: np.ndarray, data: dict, margin: float) -> None:
    """Every exclusion fence is a zone's footprint that every leg keeps the track margin
    from in plan view: a circle is a sphere's or cylinder's (about the geodetic vertical
    through the sphere's centre, the cylinder's at the ground), a polygon a prism's (at
    the ground)."""
    assert min(fence_gaps(doc, legs, data["origin"]), default=math.inf) >= margin - 0.01
    fence = doc.get("geoFence", {"circles": [], "polygons": []})
    feet = shapely.LineString(legs[:, :2])
    zones = data["nfz"]
    for circle in fence["circles"]:
        assert circle["inclusion"] is False
        lat, lon = circle["circle"]["center"]
        radius = circle["circle"]["radius"]
        match = [z for z in zones if z.get("shape", "sphere") != "prism"
                 and abs(z["radius"] - radius) < 1e-6
                 and np.hypot(*(np.array(z["center"][:2]) - _local_at(
                     lat, lon, z["center"][2] if len(z["center"]) == 3 else 0.0))) < 0.02]
        assert match, circle
        gap = min(point_segment_distance(np.array(match[0]["center"][:2]), a[:2], b[:2])
                  for a, b in zip(legs[:-1], legs[1:], strict=True)) - radius
        assert gap >= -0.02, (circle, gap)
    for polygon in fence["polygons"]:
        assert polygon["inclusion"] is False
        local = shapely.Polygon([_local_at(lat, lon, 0.0) for lat, lon in polygon["polygon"]])
        assert any(z.get("shape") == "prism" and len(z["polygon"]) == len(polygon["polygon"])
                   and local.hausdorff_distance(shapely.Polygon(z["polygon"])) < 0.02
                   for z in zones), polygon
        assert not feet.intersects(local.buffer(-0.02)), polygon


def _polygon(draw, radius: float, across: float | None = None) -> np.ndarray:
    """Vertices (n, 2) about (0, 0): star-shaped, convex or a thin rotated rectangle; with
    ``across`` (rad), a wall about 2 ``radius`` long turned within 0.6 rad of that direction."""
    kind = "thin" if across is not None else draw(st.sampled_from(
        ["star", "star", "convex", "thin"]))
    turn = draw(st.floats(0.0, 2 * math.pi)) if across is None else across + draw(
        st.floats(-0.6, 0.6))
    if kind == "thin":  # long, a few decimetres to 3 m thick
        length = draw(st.floats(radius, 3.0 * radius)) if across is None else 2 * radius
        width = draw(st.floats(0.2, 3.0))
        corners = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * [length,
                                                                                     width]
    else:
        n = draw(st.integers(3, 12))
        jitter = np.array(draw(st.lists(st.floats(0.0, 0.4), min_size=n, max_size=n)))
        angle = 2 * math.pi * (np.arange(n) + jitter) / n  # sorted, every gap < pi
        if kind == "star":
            spread = np.array(draw(st.lists(st.floats(0.35, 1.0), min_size=n, max_size=n)))
            corners = np.column_stack([np.cos(angle), np.sin(angle)]) * (radius * spread)[:, None]
        else:  # on an ellipse: convex
            aspect = draw(st.floats(0.25, 1.0))
            corners = np.column_stack([np.cos(angle), aspect * np.sin(angle)]) * radius
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    return corners @ rotation.T


@st.composite
def mixed_scenes(draw) -> tuple[dict, str]:
    """A valid scenario dict, start and goal clear of every solid by clearance + 0.5 m, and
    the firmware to plan for."""
    offset = draw(st.sampled_from([0.0, 0.0, 0.0, 2_000.0, 40_000.0]))
    size = np.array([draw(st.floats(40, 250)), draw(st.floats(40, 250)), draw(st.floats(15, 80))])
    planar = draw(st.integers(0, 4)) == 0
    low = np.array([offset, -0.5 * offset, 0.0])
    high = low + size
    clearance = draw(st.sampled_from([0.0, 0.5, 1.0, 2.0]) | st.floats(0.0, 2.0).map(
        lambda c: round(c, 2)))
    firmware = draw(st.sampled_from(["ardupilot", "ardupilot", "px4"]))

    def point(fx, fy) -> np.ndarray:
        z = draw(st.floats(2.0, float(size[2]))) if not planar else 0.6 * size[2]
        return low + np.array([fx * size[0], fy * size[1], z])

    start = point(draw(st.floats(0.02, 0.3)), draw(st.floats(0.02, 0.3)))
    goal = point(draw(st.floats(0.7, 0.98)), draw(st.floats(0.7, 0.98)))
    if planar:
        low[2] = high[2] = start[2]
    # Mostly keep the vertical climb and landing clear of the zones (else exit 2 at once).
    columns = [(np.array([*p[:2], 0.0]), p) for p in (start, goal)]
    column_reach = clearance + TRACK_MARGIN[firmware] + 1.0 if draw(
        st.integers(0, 4)) else -math.inf
    zones = []
    for _ in range(draw(st.integers(0, 12) | st.integers(4, 12))):
        where = draw(st.sampled_from(["anywhere", "line", "line", "column"]))
        if where == "anywhere":  # a little beyond the bounds too
            center = low + np.array([draw(st.floats(-0.1, 1.1)) for _ in range(3)]) * np.maximum(
                high - low, 1.0)
        elif where == "line":  # on or near the straight line: go around, over or under
            center = start + draw(st.floats(0.1, 0.9)) * (goal - start)
            center += [draw(st.floats(-8, 8)) for _ in range(3)]
            if planar:
                center[2] = start[2] + draw(st.floats(-3, 3))
        else:  # beside or under the start or goal: near the climb or the landing
            end_point = start if draw(st.booleans()) else goal
            center = end_point + [draw(st.floats(-6, 6)), draw(st.floats(-6, 6)),
                                  -draw(st.floats(0, float(end_point[2])))]
        radius = draw(st.floats(1.0, max(1.0, 0.25 * float(size[:2].min()))))
        kind = draw(st.sampled_from(["sphere", "sphere", "cylinder", "cylinder", "cylinder",
                                     "prism", "prism", "prism", "prism", "wall"]))
        across = None
        if kind == "wall":  # a thin prism across the straight line, up to the box's size
            kind, radius = "prism", float(np.hypot(*size[:2])) * draw(st.floats(0.2, 0.6))
            across = math.atan2(*(goal - start)[1::-1]) + 0.5 * math.pi
        if kind == "sphere":
            zone = {"center": center.round(3).tolist(), "radius": round(radius, 3)}
        else:
            if kind == "cylinder":
                zone = {"shape": "cylinder", "center": center[:2].round(3).tolist(),
                        "radius": round(radius, 3)}
            else:
                vertices = (center[:2] + _polygon(draw, radius, across)).round(3)
                footprint = shapely.Polygon(vertices)
                if not (footprint.is_valid and footprint.area > 0.05):
                    continue
                zone = {"shape": "prism", "polygon": vertices.tolist()}
            # floor: the ground or up to the drawn centre's height; ceiling: unlimited or
            # 1 m to 1.2 box heights above the floor (often below the top: fly over it)
            floor = 0.0
            if draw(st.booleans()):
                floor = round(draw(st.floats(0.0, max(0.0, float(center[2])))), 3)
                zone["floor"] = floor
            if draw(st.integers(0, 2)):
                zone["ceiling"] = round(floor + draw(st.floats(1.0, 1.2 * float(size[2]))), 3)
        clear = zone_clearances(np.vstack([start, start]), [zone], math.inf)[0], \
            zone_clearances(np.vstack([goal, goal]), [zone], math.inf)[0]
        if min(clear) <= clearance + 0.5 + 0.5 * STEP:  # the start or goal is inside
            continue
        if min(zone_clearances(np.vstack(c), [zone], math.inf)[0] for c in columns
               ) < column_reach + 0.5 * STEP:
            continue
        zones.append(zone)
    return {
        "name": "mixed property", "origin": ORIGIN,
        "bounds": {"min": low.tolist(), "max": high.tolist()},
        "start": start.tolist(), "goal": goal.tolist(), "nfz": zones, "clearance": clearance,
        "planner": {"particles": 20, "iterations": 20, "seed": draw(st.integers(1, 1000))},
    }, firmware


def _scene(bounds, start, goal, nfz, clearance=1.0, offset=(0.0, 0.0)) -> dict:
    """A scenario dict for the explicit examples (``offset`` m east and north)."""
    move = np.array([*offset, 0.0])
    return {"name": "mixed example", "origin": ORIGIN,
            "bounds": {"min": (move + bounds[0]).tolist(), "max": (move + bounds[1]).tolist()},
            "start": (move + start).tolist(), "goal": (move + goal).tolist(),
            "nfz": [dict(z, center=(move[:len(z["center"])] + z["center"]).tolist())
                    if "center" in z else dict(z, polygon=(move[:2] + z["polygon"]).tolist())
                    for z in nfz],
            "clearance": clearance, "planner": {"particles": 20, "iterations": 20, "seed": 1}}


BOX = ([0, 0, 0], [100, 100, 40])
# A wall across the whole box, 20 m high under a 40 m top: the path must fly over it.
OVER_WALL = _scene(BOX, [5, 5, 10], [95, 90, 15], [
    {"shape": "prism", "polygon": [[-10, 45], [110, 45], [110, 55], [-10, 55]], "ceiling": 20},
    {"shape": "cylinder", "center": [70, 70], "radius": 6, "floor": 5, "ceiling": 30},
    {"center": [30, 30, 12], "radius": 5}], offset=(40_000.0, -20_000.0))
# A low cylinder under the start: the climb is blocked (exit 2).
CLIMB_BLOCKED = _scene(BOX, [10, 10, 10], [90, 90, 20], [
    {"shape": "cylinder", "center": [10, 10], "radius": 3, "ceiling": 5},
    {"shape": "prism", "polygon": [[40, 40], [60, 40], [50, 60]]}])
# A planar box cut by a row of unlimited cylinders and a prism: no path (exit 3).
WALLED = _scene(([0, 0, 15], [100, 100, 15]), [50, 10, 15], [50, 90, 15], [
    *({"shape": "cylinder", "center": [x, 50], "radius": 8} for x in range(0, 90, 10)),
    {"shape": "prism", "polygon": [[85, 45], [105, 45], [105, 55], [85, 55]]}], clearance=0.5)


@settings(max_examples=80, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(scene=mixed_scenes(), end=st.sampled_from([None, "land", "none", "loiter", "rtl"]),
       output=st.sampled_from([(".plan", False), (".plan", True), (".waypoints", False)]))
@example(scene=(OVER_WALL, "px4"), end=None, output=(".plan", True))
@example(scene=(OVER_WALL, "ardupilot"), end="rtl", output=(".waypoints", False))
@example(scene=(CLIMB_BLOCKED, "ardupilot"), end="land", output=(".plan", False))
@example(scene=(WALLED, "ardupilot"), end="none", output=(".plan", True))
def test_mixed_zone_missions_pass_check_and_an_independent_shapely_check(scene, end, output):
    data, firmware = scene
    suffix, geofence = output
    with tempfile.TemporaryDirectory() as folder:
        scene_file, out = Path(folder, "scene.json"), Path(folder, f"m{suffix}")
        scene_file.write_text(json.dumps(data))
        args = ["plan", str(scene_file), "-q", "-o", str(out), "--firmware", firmware]
        args += ["--end", end] if end else []
        args += ["--geofence"] if geofence else []
        with mock.patch.object(auto, "FALLBACK_RESTARTS", FALLBACK_RESTARTS):
            run = CliRunner().invoke(main, args)
        assert run.exit_code in (0, 2, 3), (run.exit_code, run.output, run.stderr,
                                             json.dumps(data))
        if run.exit_code == 2 and "takes off to at least" in run.stderr:
            event("exit 2: the start is lower than the firmware's least takeoff")
        elif run.exit_code == 2:
            assert "blocks the" in run.stderr, run.stderr
            event("exit 2: climb or landing blocked")
        if run.exit_code == 3:
            event("exit 3: no feasible path")
        if run.exit_code != 0:
            assert not out.exists()
            return
        check = CliRunner().invoke(main, ["check", str(out), str(scene_file)])
        assert check.exit_code == 0, (check.output, json.dumps(data))
        legs = file_legs(out, suffix, data["origin"])
        if geofence:
            _check_fence(json.loads(out.read_text()), legs, data, TRACK_MARGIN[firmware])
    planar = data["bounds"]["min"][2] == data["bounds"]["max"][2]
    event(f"exit 0: written ({'planar' if planar else '3D'})")
    if _flies_over(legs, data["nfz"]):
        event("a leg passes over or under a cylinder or prism")
    need = data["clearance"] + TRACK_MARGIN[firmware]
    found = zone_clearances(legs, data["nfz"], near=need + 1.0)
    assert min(found, default=math.inf) >= data["clearance"] - 1e-6, (found, json.dumps(data))
    assert min(found, default=math.inf) >= need - SLACK, (found, json.dumps(data))
    airborne = legs[1:-1] if end in (None, "land") else legs[1:]  # not the ground points
    bounds = data["bounds"]
    assert np.all(airborne >= np.array(bounds["min"]) - 0.011)
    assert np.all(airborne <= np.array(bounds["max"]) + 0.011)
