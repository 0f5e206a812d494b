"""Heights far from the origin (issue 15, item 2): a zone's AMSL limit, a mission item's
altitude and a logged altitude compare on one scale at any distance.

The judge here is tests/independent.py's textbook geodesy: a mission file's legs are
read as latitude, longitude and altitude AMSL (home altitude + relative altitude, linear
along each leg as autopilots fly them), the zone file's polygon goes to plan view with
the textbook ENU, and the legs must clear the zone's AMSL floor by the clearance + the
firmware's track margin. On the plane tangent at the origin, which lies d^2/2R above
the level surface (5 m at 8 km), a floor 8 km out sat 5 m off.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import shapely
from click.testing import CliRunner
from flightlog_writers import write_tlog
from hypothesis import given, settings
from hypothesis import strategies as st
from independent import file_geodetic_legs, local

from uavplan.cli import main

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
TRACK_MARGIN = 1.5  # m, ArduPilot's default (README "Track margin")
CLEARANCE = 1.0
SLACK = 0.03  # m: 1e-7 degree and 1 cm rounding of the items, the 0.25 m sampling


def _east_north(lat: float, lon: float) -> np.ndarray:
    return local(lat, lon, ORIGIN["alt"], ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"])[:2]


def _lon_lat(east: float, north: float) -> list[float]:
    """[lon, lat] whose textbook plan view is (east, north), by Newton steps."""
    lat, lon = ORIGIN["lat"], ORIGIN["lon"]
    for _ in range(8):
        miss = np.array([east, north]) - _east_north(lat, lon)
        lat += miss[1] / 111_200.0
        lon += miss[0] / (111_320.0 * math.cos(math.radians(lat)))
    return [lon, lat]


def _zone_file(path: Path, corners: np.ndarray, floors: list[tuple]) -> Path:
    """A GeoJSON file: one polygon (``corners`` east/north m) per (lower, upper) pair of
    AMSL limits, None for the ground."""
    ring = [_lon_lat(*c) for c in corners]
    features = []
    for k, (lower, upper) in enumerate(floors):
        props = {"upperLimit": upper, "upperVerticalReference": "AMSL"}
        if lower is not None:
            props |= {"lowerLimit": lower, "lowerVerticalReference": "AMSL"}
        features.append({"type": "Feature", "id": f"Z{k}", "properties": props,
                         "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]}})
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return path


def _slot_scene(tmp_path: Path, east: float, north: float, heading: float,
                floor_amsl: float, gap: float) -> tuple[Path, dict]:
    """A 380 m run around (east, north) along ``heading`` (rad from east) under a zone
    whose AMSL floor is ``floor_amsl``, over one whose ceiling is ``gap`` m lower: the
    path must fly the slot between them."""
    along = np.array([math.cos(heading), math.sin(heading)])
    across = np.array([-along[1], along[0]])
    centre = np.array([east, north])
    corners = np.array([centre + a * along + b * across
                        for a, b in ((-100, -300), (100, -300), (100, 300), (-100, 300))])
    zones = _zone_file(tmp_path / "zones.geojson", corners,
                       [(floor_amsl, floor_amsl + 150.0), (None, floor_amsl - gap)])
    z = floor_amsl - gap / 2 - ORIGIN["alt"]  # the middle of the slot, m above origin.alt
    start, goal = centre - 190 * along, centre + 190 * along
    low = np.minimum(start, goal) - 60
    high = np.maximum(start, goal) + 60
    data = {"origin": ORIGIN, "bounds": {"min": [*low, 0.0], "max": [*high, z + 20.0]},
            "start": [*start, z], "goal": [*goal, z], "nfz": [], "clearance": CLEARANCE,
            "airspace": [zones.name]}
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(data))
    return path, {"corners": corners, "floor": floor_amsl, "ceiling": floor_amsl - gap}


def _slot_clearance(mission: Path, slot: dict) -> float:
    """Smallest 3D distance (m) of the file's legs from the two zones, sampled every
    0.25 m: plan view by the textbook ENU, heights as altitudes AMSL."""
    legs = file_geodetic_legs(mission, mission.suffix)
    footprint = shapely.Polygon(slot["corners"])
    worst = math.inf
    for a, b in zip(legs[:-1], legs[1:], strict=True):
        pa, pb = _east_north(*a[:2]), _east_north(*b[:2])
        n = max(2, int(math.hypot(*(pb - pa), b[2] - a[2]) / 0.25) + 1)
        t = np.linspace(0.0, 1.0, n)
        plan = pa + t[:, None] * (pb - pa)
        alt = a[2] + t * (b[2] - a[2])
        flat = shapely.distance(shapely.points(plan), footprint)
        for below in (slot["floor"] - alt, alt - slot["ceiling"]):  # > 0: out of that zone
            distance = np.where(below > 0, np.hypot(flat, below),
                                np.where(flat > 0, flat, below))
            worst = min(worst, float(distance.min()))
    return worst


def _plan(scene: Path, out: Path):
    return CliRunner().invoke(main, ["plan", str(scene), "-o", str(out), "-q"])


def test_a_slot_under_an_amsl_floor_8_km_out_is_flown_in_the_slot(tmp_path):
    """The audit's case: a 560 m AMSL floor 8 km out. On the tangent plane the legs flew
    at 561.07 m AMSL, 1 m inside, while plan said they cleared it by 4 m."""
    scene, slot = _slot_scene(tmp_path, 8_000.0, 0.0, 0.0, 560.0, 6.0)
    out = tmp_path / "slot.waypoints"
    result = _plan(scene, out)
    assert result.exit_code == 0, result.output
    assert _slot_clearance(out, slot) >= CLEARANCE + TRACK_MARGIN - SLACK
    check = CliRunner().invoke(main, ["check", str(out), str(scene)])
    assert check.exit_code == 0, check.output


@settings(max_examples=6, derandomize=True, deadline=None, database=None)
@given(distance=st.floats(3_000.0, 60_000.0), bearing=st.floats(0.0, 2 * math.pi),
       heading=st.floats(0.0, 2 * math.pi), floor=st.floats(540.0, 620.0),
       gap=st.floats(5.6, 9.0))
def test_slots_under_amsl_floors_far_out_are_flown_in_the_slot(distance, bearing, heading,
                                                               floor, gap):
    """Property: AMSL-limited zone files 3-60 km out in any direction, a slot 5.6-9 m
    high (5 m needed): the written legs keep clearance + track margin from both zones,
    judged on altitudes AMSL by the independent geodesy."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        scene, slot = _slot_scene(tmp, distance * math.cos(bearing),
                                  distance * math.sin(bearing), heading, floor, gap)
        out = tmp / "slot.plan"
        result = _plan(scene, out)
        assert result.exit_code == 0, result.output
        assert _slot_clearance(out, slot) >= CLEARANCE + TRACK_MARGIN - SLACK


def test_a_track_logged_inside_an_amsl_floor_8_km_out_is_inside(tmp_path):
    """A log at 561 m AMSL under a zone whose floor is 560 m AMSL, 8 km out: 1 m inside
    (the tangent plane put it 3.64 m below the floor, exit 0)."""
    corners = np.array([[7_900.0, -200.0], [8_100.0, -200.0], [8_100.0, 200.0],
                        [7_900.0, 200.0]])
    zones = _zone_file(tmp_path / "zones.geojson", corners, [(560.0, 700.0)])
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({
        "origin": ORIGIN, "bounds": {"min": [7_500, -300, 0], "max": [8_500, 300, 150]},
        "start": [7_600, 0, 10], "goal": [8_400, 0, 10], "clearance": 0.0,
        "airspace": [zones.name]}))
    west, east = _lon_lat(7_600.0, 0.0), _lon_lat(8_400.0, 0.0)
    t = np.arange(0.0, 200.0, 0.5)
    share = np.clip((t - 20.0) / 160.0, 0.0, 1.0)  # 20 s climb, 160 s across, 20 s down
    alt = ORIGIN["alt"] + np.interp(t, [0, 10, 20, 180, 190, 200], [0, 0, 73, 73, 0, 0])
    flight = np.column_stack([t + 3.0, west[1] + share * (east[1] - west[1]),
                              west[0] + share * (east[0] - west[0]), alt, alt - ORIGIN["alt"]])
    log = tmp_path / "far.tlog"
    write_tlog(log, flight)
    result = CliRunner().invoke(main, ["check-flight", str(log), str(scene)])
    assert result.exit_code == 4, result.output
    assert "enters nfz[0]" in result.output
    assert "min clearance -1.000 m" in result.output
