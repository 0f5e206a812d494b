"""Issue 15 item 1: a segment that passes straight through a cylinder or prism (both ends
outside) enters it. Its signed clearance is minus the depth of its deepest point (a
point's depth: its distance to the solid's boundary), for the kernel and for ``check``
and ``check-flight``; shapely and dense samples are the judges."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from conftest import scene
from flightlog_writers import fly, write_tlog
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymap3d import enu2geodetic

from uavplan.cli import main
from uavplan.flight.judge import local_track
from uavplan.flight.logs import read_track
from uavplan.world.scenario import Origin, parse_scenario
from uavplan.world.solids import Cylinders, Prisms

ORIGIN = Origin(47.397742, 8.545594, 488.0)
PRISM = {"shape": "prism", "polygon": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "ceiling": 30}
CYLINDER = {"shape": "cylinder", "center": [0, 0], "radius": 2, "ceiling": 30}


def run(*args) -> object:
    return CliRunner().invoke(main, [str(a) for a in args])


def _write(path: Path, data: dict) -> Path:
    path.write_text(json.dumps(data))
    return path


def _straddling_flight(tmp_path: Path) -> tuple[Path, np.ndarray]:
    """A 1 Hz, 15 m/s log along y = 50, z = 15, and the midpoint (x, y) of two airborne
    samples in the middle of the cruise: a 4 m solid there lies between them."""
    flight = fly(np.array([[5, 50, 0], [5, 50, 15], [95, 50, 15], [95, 50, 0]], float),
                 ORIGIN, speed=15.0, rate=1.0, wait=1.0)
    log = tmp_path / "straddle.tlog"
    write_tlog(log, flight)
    points = local_track(read_track(log), parse_scenario(scene()))
    level = np.flatnonzero(np.abs(points[:, 2] - 15.0) < 0.01)
    k = level[len(level) // 2]
    return log, 0.5 * (points[k, :2] + points[k + 1, :2])


def _placed(zone: dict, at: np.ndarray) -> dict:
    zone = dict(zone)
    if zone["shape"] == "prism":
        zone["polygon"] = (np.array(zone["polygon"], float) + at).tolist()
    else:
        zone["center"] = at.tolist()
    return zone


def test_check_flight_of_samples_straddling_a_prism_or_cylinder_exits_4_enters(tmp_path):
    log, middle = _straddling_flight(tmp_path)
    for zone in (PRISM, CYLINDER):
        placed = _placed(zone, middle)
        data = scene(start=[5, 50, 15], goal=[95, 50, 15], nfz=[placed], clearance=0.0)
        path = _write(tmp_path / "scene.json", data)
        points = local_track(read_track(log), parse_scenario(data))
        s = parse_scenario(data)
        assert (s.zones.clearance(points, points)[:, 0] > 0).all()  # no sample inside
        result = run("check-flight", log, path)
        assert result.exit_code == 4, (zone["shape"], result.output)
        assert "track enters nfz[0]" in result.stdout
        assert "(clearance -2.00 m)" in result.stdout  # through the middle: 2 m deep


def _waypoints(path: Path, legs: list) -> Path:
    """A QGC WPL 110 file: home at the first point, then relative-altitude waypoints."""
    lines = ["QGC WPL 110"]
    for seq, (x, y, z) in enumerate(legs):
        lat, lon, _ = enu2geodetic(x, y, 0.0, ORIGIN.lat, ORIGIN.lon, ORIGIN.alt)
        frame, alt = (0, ORIGIN.alt) if seq == 0 else (3, z)
        lines.append(f"{seq}\t{int(seq == 0)}\t{frame}\t16\t0\t0\t0\t0\t{lat:.9f}\t{lon:.9f}"
                     f"\t{alt:.6f}\t1")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_check_of_a_leg_crossing_a_prism_exits_4_enters(tmp_path):
    mission = _waypoints(tmp_path / "cross.waypoints", [(5, 50, 0), (5, 50, 15), (95, 50, 15)])
    zone = {"shape": "prism", "polygon": [[40, 45], [50, 45], [50, 55], [40, 55]],
            "ceiling": 30}
    for clearance in (0.0, 2.0):
        data = scene(start=[5, 50, 15], goal=[95, 50, 15], nfz=[zone], clearance=clearance)
        path = _write(tmp_path / "scene.json", data)
        result = run("check", mission, path, "--track-margin", "0")
        assert result.exit_code == 4, result.output
        found = re.search(r"enters nfz\[0\] \(clearance (-[\d.]+) m\)", result.stdout)
        assert found and float(found[1]) == pytest.approx(-5.0, abs=0.01)  # 5 m deep mid-leg
        assert "clearance 0.000 m" not in result.output


# --- the kernel against shapely and dense samples ------------------------------------


def _oracle(a, b, footprint, floor, ceiling, radius=None, samples=4001):
    """(whether segment a->b meets the solid, the deepest of ``samples`` points' depths):
    shapely's intersection and plan-view boundary distances (a cylinder's: r - rho)."""
    t = np.linspace(0.0, 1.0, samples)
    p = a + t[:, None] * (b - a)
    if radius is None:
        inside = shapely.contains_xy(footprint, p[:, 0], p[:, 1])
        plan = shapely.distance(shapely.points(p[:, :2]), footprint.exterior)
    else:
        plan = radius - np.hypot(p[:, 0], p[:, 1])
        inside = plan > 0
    inside &= (p[:, 2] > floor) & (p[:, 2] < ceiling)
    depth = np.where(inside, np.minimum(plan, np.minimum(p[:, 2] - floor, ceiling - p[:, 2])),
                     0.0)
    # meets the open solid: the plan-view line meets the polygon's interior where z is
    # strictly between floor and ceiling (cut the segment to that slab first)
    dz = b[2] - a[2]
    if dz == 0:
        lo, hi = (0.0, 1.0) if floor < a[2] < ceiling else (1.0, 0.0)
    else:
        cuts = sorted([(floor - a[2]) / dz, (ceiling - a[2]) / dz])
        lo, hi = max(cuts[0], 0.0), min(cuts[1], 1.0)
    meets = False
    if lo < hi:
        part = shapely.LineString([a[:2] + lo * (b - a)[:2], a[:2] + hi * (b - a)[:2]]) \
            if np.any(a[:2] != b[:2]) else shapely.Point(a[:2])
        if part.geom_type == "Point":
            meets = bool(footprint.contains(part))
        else:
            meets = bool(part.intersects(footprint) and not part.touches(footprint))
    return meets, float(depth.max())


def _polygon(draw, convex: bool) -> np.ndarray:
    n = draw(st.integers(3, 12))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=n, max_size=n,
                                            unique=True))))
    if convex:
        radii = np.full(n, draw(st.floats(2, 25)))
    else:
        radii = np.array(draw(st.lists(st.floats(2, 25), min_size=n, max_size=n)))
    ring = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    if draw(st.booleans()):
        ring = ring[::-1]  # clockwise
    return ring


@st.composite
def solid_and_segment(draw):
    kind = draw(st.sampled_from(["cylinder", "prism", "convex"]))
    floor = draw(st.floats(-10, 10))
    ceiling = floor + draw(st.floats(0.5, 40)) if draw(st.booleans()) else np.inf
    a = np.array(draw(st.tuples(*[st.floats(-40, 40)] * 2, st.floats(-20, 60))))
    b = np.array(draw(st.tuples(*[st.floats(-40, 40)] * 2, st.floats(-20, 60))))
    how = draw(st.sampled_from(["free", "level", "vertical", "through"]))
    if how == "level":
        b[2] = a[2]
    elif how == "vertical":
        b[:2] = a[:2]
    elif how == "through":  # ends outside, the middle near the axis
        middle = np.array([*draw(st.tuples(*[st.floats(-3, 3)] * 2)),
                           draw(st.floats(floor - 2, min(ceiling, floor + 40) + 2))])
        b = 2 * middle - a
    if kind == "cylinder":
        radius = draw(st.floats(1, 25))
        polygon = None
    else:
        radius = None
        polygon = _polygon(draw, convex=kind == "convex")
    return kind, polygon, radius, floor, ceiling, a, b


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(solid_and_segment())
def test_crossing_clearance_is_negative_iff_the_segment_meets_the_solid(case):
    kind, polygon, radius, floor, ceiling, a, b = case
    if kind == "cylinder":
        solid = Cylinders(np.array([0]), np.zeros((1, 2)), np.array([radius]),
                          np.array([floor]), np.array([ceiling]))
        footprint = shapely.Point(0, 0).buffer(radius, quad_segs=512)
    else:
        solid = Prisms.from_polygons([0], [polygon], [floor], [ceiling])
        footprint = shapely.Polygon(polygon)
        if not footprint.is_valid:
            return  # not a simple polygon (the scenario refuses it)
    clearance = float(solid.clearance(a[None], b[None])[0, 0])
    meets, deepest = _oracle(a, b, footprint, floor, ceiling, radius)
    # the circle's 512-gon lies within 2e-5 r of the circle: near-tangent cases are fuzzy
    fuzzy = 1e-4 * radius if kind == "cylinder" else 1e-9
    if meets and deepest > fuzzy:
        assert clearance < 0.0, (clearance, deepest)
    if clearance < -fuzzy:
        assert meets, clearance
    if not meets:
        assert clearance >= -fuzzy
    # never shallower than the dense samples' deepest point (1e-9 m), never deeper than
    # the truth (the samples are within half their spacing of it: 1-Lipschitz)
    spacing = float(np.linalg.norm(b - a)) / 4000
    depth = max(-clearance, 0.0)
    assert depth >= deepest - 1e-9 - fuzzy
    assert depth <= deepest + 0.5 * spacing + fuzzy + 1e-9
