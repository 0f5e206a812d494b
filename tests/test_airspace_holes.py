"""A zone with a hole lets a path through the hole (issue 18): the reader cuts holes out
of file polygons, and the --geofence it writes never excludes where the legs fly."""

from __future__ import annotations

import json

import numpy as np
import pymap3d
import shapely
from click.testing import CliRunner
from conftest import scene
from independent import enu, file_legs

from uavplan.cli import main

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
OUTER = [(-200, -200), (200, -200), (200, 200), (-200, 200)]
HOLE = [(-60, -60), (-60, 60), (60, 60), (60, -60)]


def _lon_lat(points):
    lat, lon, _ = pymap3d.enu2geodetic(*np.array(points, float).T, 0.0, ORIGIN["lat"],
                                       ORIGIN["lon"], ORIGIN["alt"])
    ring = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
    return ring + ring[:1]


def test_a_path_inside_a_hole_plans_and_the_fence_leaves_the_hole_free(tmp_path):
    zones = tmp_path / "ring.geojson"
    zones.write_text(json.dumps({"type": "FeatureCollection", "features": [{
        "type": "Feature", "id": "RING", "properties": {},
        "geometry": {"type": "Polygon", "coordinates": [_lon_lat(OUTER), _lon_lat(HOLE)]}}]}))
    scenario = tmp_path / "hole.json"
    scenario.write_text(json.dumps(scene(
        origin=ORIGIN, bounds={"min": [-50, -50, 0], "max": [50, 50, 40]}, nfz=[],
        start=[-40, -40, 10], goal=[40, 40, 10], clearance=2.0, airspace=["ring.geojson"])))
    out = tmp_path / "hole.plan"
    result = CliRunner().invoke(main, ["plan", str(scenario), "--geofence", "-o", str(out)])
    assert result.exit_code == 0, result.output  # the outer ring alone holds the start
    ring = shapely.Polygon(OUTER, [HOLE])
    legs = file_legs(out, ".plan", ORIGIN)[:, :2]
    path = shapely.LineString(legs)
    assert ring.distance(path) >= 2.0 + 1.5 - 0.03  # clearance + ArduPilot's track margin
    fence = json.loads(out.read_text())["geoFence"]
    polygons = [shapely.Polygon([enu(lat, lon, ORIGIN["alt"], ORIGIN["lat"], ORIGIN["lon"],
                                     ORIGIN["alt"])[:2] for lat, lon in p["polygon"]])
                for p in fence["polygons"]]
    assert len(polygons) >= 2  # the ring's pieces, each fenced
    for polygon in polygons:
        assert not polygon.intersects(path)
        assert ring.buffer(0.05).covers(polygon)  # a fence never reaches into the hole
    check = CliRunner().invoke(main, ["check", str(out), str(scenario)])
    assert check.exit_code == 0, check.output
