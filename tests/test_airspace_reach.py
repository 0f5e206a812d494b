"""Which zone-file zones are kept (issue 15 item 3): every zone that could come within the
clearance + track margin of a leg, or within the clearance of a flown track, is kept by
``plan``, ``check`` and ``check-flight`` — the filter is the margin actually applied,
around what is actually judged (the bounds, the mission's legs, the track)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pymap3d
import shapely
from click.testing import CliRunner
from conftest import scene
from flightlog_writers import fly, write_tlog
from independent import file_legs

from uavplan.cli import main
from uavplan.world.geodesy import Origin

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
# the zone's near edge is 3.5 m north of the straight line y = 0, which runs along the
# bounds' northern edge: 3.5 m from the box, more than clearance 2 + 1 m
ZONE = shapely.Polygon([(40, 3.5), (60, 3.5), (60, 20), (40, 20)])


def _files(tmp_path: Path) -> tuple[Path, Path]:
    lat, lon, _ = pymap3d.enu2geodetic(*np.array(ZONE.exterior.coords).T, 0.0,
                                       ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"])
    ring = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
    zones = tmp_path / "mast.geojson"
    zones.write_text(json.dumps({"type": "FeatureCollection", "features": [{
        "type": "Feature", "id": "MAST", "properties": {},
        "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    data = scene(origin=ORIGIN, bounds={"min": [0, -10, 0], "max": [100, 0, 40]},
                 start=[5, 0, 10], goal=[95, 0, 10], nfz=[], clearance=2.0,
                 planner={"algorithm": "auto"})
    path = tmp_path / "edge.json"
    path.write_text(json.dumps(data))
    return path, zones


def _plan_distance(plan: Path) -> float:
    legs = file_legs(plan, ".plan", ORIGIN)[:, :2]
    return min(shapely.LineString(legs[k:k + 2]).distance(ZONE) for k in range(len(legs) - 1))


def test_plan_keeps_a_zone_within_the_track_margin_of_the_box(tmp_path):
    scenario, zones = _files(tmp_path)
    out = tmp_path / "m.plan"
    result = CliRunner().invoke(main, ["plan", str(scenario), "--airspace", str(zones),
                                       "--firmware", "px4", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "1 kept" in result.stderr
    assert _plan_distance(out) >= 2.0 + 2.0 - 0.03  # clearance + PX4's track margin


def test_check_keeps_a_zone_within_the_track_margin_of_the_legs(tmp_path):
    scenario, zones = _files(tmp_path)
    straight = tmp_path / "straight.plan"
    result = CliRunner().invoke(main, ["plan", str(scenario), "--firmware", "px4",
                                       "-o", str(straight)])
    assert result.exit_code == 0, result.output
    assert _plan_distance(straight) < 4.0  # the legs run 3.5 m from the zone
    check = CliRunner().invoke(main, ["check", str(straight), str(scenario),
                                      "--airspace", str(zones)])
    assert check.exit_code == 4, check.output
    assert "MAST" in check.output


def test_check_flight_keeps_a_zone_near_a_track_that_leaves_the_box(tmp_path):
    scenario, zones = _files(tmp_path)
    # the vehicle strays 3 m north of the box, 0.5 m from the zone's edge
    waypoints = np.array([[5, 0, 0], [5, 0, 10], [50, 3.0, 10], [95, 0, 10], [95, 0, 0]])
    log = tmp_path / "stray.tlog"
    write_tlog(log, fly(waypoints, Origin(**ORIGIN)))
    result = CliRunner().invoke(main, ["check-flight", str(log), str(scenario),
                                       "--airspace", str(zones)])
    assert result.exit_code == 4, result.output
    assert "MAST" in result.output and "1 kept" in result.stderr
