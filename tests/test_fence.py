"""`--geofence`: which zones become exclusion fences (issue 15 item 4, issue 18 item 3).

A fence is a 2D column the autopilot enforces at every height; the flown track strays
from the legs by up to the track margin (README "Real autopilots"), so a fence written
must keep at least that margin from every leg in plan view, and what the path flies
through is never excluded. Judged here with shapely and tests/independent.py's geodesy.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from conftest import scene
from independent import enu, file_legs

from uavplan.cli import main

TRACK_MARGIN = {"ardupilot": 1.5, "px4": 2.0}  # README "Track margin", the defaults

# The straight line start -> goal flies at 25 m, 15 m over two low zones whose
# footprints lie 0.8 m and 0.9 m beside it in plan view, and far from one tall zone.
BESIDE_LINE = scene(
    start=[5, 50, 25], goal=[95, 50, 25],
    nfz=[{"shape": "cylinder", "center": [50, 55.8], "radius": 5, "ceiling": 10,
          "name": "low tank"},
         {"shape": "prism", "polygon": [[20, 50.9], [30, 50.9], [30, 60], [20, 60]],
          "ceiling": 10, "name": "low shed"},
         {"shape": "cylinder", "center": [50, 85], "radius": 5, "name": "mast"}])


def _plan(write_scene, tmp_path, data, *options):
    out = tmp_path / "m.plan"
    run = CliRunner().invoke(main, ["plan", str(write_scene(data)), "-o", str(out),
                                    "--geofence", *options])
    assert run.exit_code == 0, run.output
    return out, run


def _local(lat, lon, z, origin):
    """Local (x, y) of the geodetic vertical through (lat, lon) at local height ``z``."""
    h = origin["alt"]
    for _ in range(4):
        p = enu(lat, lon, h, origin["lat"], origin["lon"], origin["alt"])
        h -= p[2] - z
    return p[:2]


def fence_gaps(doc: dict, legs: np.ndarray, origin: dict, step: float = 0.05) -> list[float]:
    """Each written fence's least plan-view distance (m) from the polyline ``legs``
    (local ENU), negative inside: the column is taken where the autopilot enforces it,
    the geodetic vertical over its latitudes and longitudes, at each sample's height
    (in 1 m height bands; at 40 km the column leans 6 mm per metre of height)."""
    parts = [legs[:1]]
    for a, b in zip(legs[:-1], legs[1:], strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
        parts.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    samples = np.vstack(parts)
    bands = np.round(samples[:, 2])
    fence = doc.get("geoFence", {"circles": [], "polygons": []})
    gaps = []
    for circle in fence["circles"]:
        lat, lon = circle["circle"]["center"]
        gap = math.inf
        for z in np.unique(bands):
            at = samples[bands == z]
            c = _local(lat, lon, z, origin)
            gap = min(gap, float(np.hypot(*(at[:, :2] - c).T).min()) - circle["circle"]["radius"])
        gaps.append(gap - 0.5 * step)
    for polygon in fence["polygons"]:
        gap = math.inf
        for z in np.unique(bands):
            at = samples[bands == z]
            ring = shapely.Polygon([_local(lat, lon, z, origin) for lat, lon in polygon["polygon"]])
            inside = shapely.contains_xy(ring, at[:, 0], at[:, 1])
            gap = min(gap, -1.0 if inside.any() else float(
                shapely.distance(ring, shapely.points(at[:, :2])).min()))
        gaps.append(gap - 0.5 * step)
    return gaps


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_low_zones_beside_the_legs_are_not_fenced_and_a_warning_names_them(
        write_scene, tmp_path, firmware):
    out, run = _plan(write_scene, tmp_path, BESIDE_LINE, "--firmware", firmware)
    doc = json.loads(out.read_text())
    fence = doc["geoFence"]
    assert [c["circle"]["radius"] for c in fence["circles"]] == [5]  # the mast only
    assert fence["polygons"] == []
    (warning,) = [line for line in run.stderr.splitlines() if "fence: not exported" in line]
    assert 'nfz[0] "low tank"' in warning and 'nfz[1] "low shed"' in warning
    assert f"{TRACK_MARGIN[firmware]:g} m" in warning and "mast" not in warning
    legs = file_legs(out, ".plan", BESIDE_LINE["origin"])
    assert min(fence_gaps(doc, legs, BESIDE_LINE["origin"])) >= TRACK_MARGIN[firmware] - 0.01


def test_a_smaller_track_margin_fences_them(write_scene, tmp_path):
    out, run = _plan(write_scene, tmp_path, BESIDE_LINE, "--track-margin", "0.5")
    fence = json.loads(out.read_text())["geoFence"]
    assert len(fence["circles"]) == 2 and len(fence["polygons"]) == 1
    assert "not exported" not in run.stderr
