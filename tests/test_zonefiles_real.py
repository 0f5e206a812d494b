"""The nine published zone files in ../shared/real/zones (issue 18): each read right —
limits, shape, restriction and schedule checked against a reading of its own here (json,
shapely and tests/independent.py's textbook geodesy; no uavplan parsing) — or refused with
a reason that is true."""

from __future__ import annotations

import functools
import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from independent import enu

from uavplan.cli import main
from uavplan.core.errors import ScenarioError
from uavplan.world.geodesy import Origin
from uavplan.world.zonefiles import Region, parse_time, read_zone_file, select

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "real" / "zones"
FOOT = 0.3048
if not REAL.is_dir():
    if os.environ.get("CI") == "true":
        raise RuntimeError(f"{REAL} is missing: CI must read the real zone files")
    pytest.skip("../shared/real/zones is not here", allow_module_level=True)


def raw(name: str) -> dict:
    """The file as published, decoded afresh (tests may change it)."""
    return json.loads(_text(name))


@functools.cache
def _text(name: str) -> str:
    return (REAL / name).read_text()


def local_polygon(rings: list, origin: Origin) -> shapely.Polygon:
    """The textbook ENU projection of [lon, lat] rings at the origin's height."""
    def project(ring):
        return [enu(lat, lon, origin.alt, origin.lat, origin.lon, origin.alt)[:2]
                for lon, lat, *_ in ring]
    return shapely.Polygon(project(rings[0]), [project(r) for r in rings[1:]])


def union(zones) -> shapely.Geometry:
    return shapely.unary_union([shapely.Polygon(z.entry["polygon"]) for z in zones])


def limits(zone) -> tuple[float, float]:
    return zone.entry["floor"], zone.entry.get("ceiling", math.inf)


def test_swiss_cis_ed269_uaszonelist_with_string_limits():
    data = raw("interuss-monitoring_cis_source_sample_ed269.json")
    zone = data["UASZoneList"][0]
    volume = zone["geometry"][0]
    lon, lat = volume["horizontalProjection"]["coordinates"][0][0]
    origin = Origin(lat, lon, 400.0)
    read = read_zone_file(REAL / "interuss-monitoring_cis_source_sample_ed269.json", origin)
    assert read.format == "ED-269" and len(read.zones) == 1 and not read.warnings
    (ours,) = read.zones
    assert ours.name == f"{zone['identifier']} ({zone['name']})"
    assert ours.restriction == zone["restriction"] == "REQ_AUTHORISATION"
    assert volume["lowerLimit"] == "0" and volume["upperLimit"] is None
    assert limits(ours) == (0.0, math.inf)  # AGL "0" .. null: ground to unlimited
    theirs = local_polygon(volume["horizontalProjection"]["coordinates"], origin)
    assert shapely.Polygon(ours.entry["polygon"]).symmetric_difference(theirs).area < 1e-3
    # permanent, with one blank daily period (no day, no times): always active
    assert zone["applicability"][0]["dailyPeriod"][0]["day"] == []
    assert select(read.zones, parse_time("2026-03-04T03:00Z")) == read.zones


def test_che1_ed269_volumes_limits_units_and_schedules():
    data = raw("interuss-dss_geo-awareness-che-1.ed269.json")
    origin = Origin(46.6, 7.2, 600.0)
    read = read_zone_file(REAL / "interuss-dss_geo-awareness-che-1.ed269.json", origin)
    volumes = [(f, v) for f in data["features"] for v in f["geometry"]]
    assert len(read.zones) == len(volumes) == 10
    for ours, (feature, volume) in zip(read.zones, volumes, strict=True):
        unit = FOOT if volume["uomDimensions"] == "FT" else 1.0
        expected = []
        for key in ("lower", "upper"):
            z = float(volume[f"{key}Limit"]) * unit
            expected.append(z - origin.alt if volume[f"{key}VerticalReference"] == "AMSL" else z)
        assert limits(ours) == pytest.approx(expected), ours.name
        assert ours.restriction == feature["restriction"]
        projection = volume["horizontalProjection"]
        if projection["type"] == "Circle":
            cx, cy = enu(projection["center"][1], projection["center"][0], origin.alt,
                         origin.lat, origin.lon, origin.alt)[:2]
            assert ours.entry["shape"] == "cylinder"
            assert ours.entry["radius"] == projection["radius"] * unit
            assert np.hypot(*(np.array(ours.entry["center"]) - [cx, cy])) < 1e-3
        else:
            theirs = local_polygon(projection["coordinates"], origin)
            assert union([ours]).symmetric_difference(theirs).area < 1e-3 * theirs.area
    montreux = [z for z in read.zones if z.identifier == "Montreux Concert Area"]
    at = {"2022-07-02T18:00Z": 1, "2022-07-02T16:59Z": 0, "2022-07-04T18:00Z": 0,
          "2023-07-01T18:00Z": 0}  # SAT/SUN 17:00-23:59:59Z, 2022-06-15..2023-06-15
    for when, count in at.items():
        assert len(select(montreux, parse_time(when))) == count, when
    reichenbach = [z for z in read.zones if z.identifier == "Flugplatz Reichenbach"]
    assert [z.name for z in reichenbach] == [f"Flugplatz Reichenbach volume {k} of 3"
                                             for k in (1, 2, 3)]


@pytest.mark.parametrize("name", ["interuss-monitoring_cis_source_sample_ed318.json",
                                  "UASGeoZones-ED-318_Example_Collection.json"])
def test_ed318_layers_types_circles_collections_and_schedules(name):
    data = raw(name)
    first = data["features"][0]["geometry"]
    first = first.get("geometries", [first])[0]
    lon, lat = first["coordinates"][0][0]
    origin = Origin(lat, lon, 300.0)
    read = read_zone_file(REAL / name, origin)
    assert read.format == "ED-318" and not read.warnings
    expected = []
    for feature in data["features"]:
        geometry = feature["geometry"]
        for member in geometry.get("geometries", [geometry]):
            expected.append((feature["properties"], member))
    assert len(read.zones) == len(expected)
    for ours, (props, member) in zip(read.zones, expected, strict=True):
        layer = member["layer"]
        unit = FOOT if layer.get("uom", "m").lower() == "ft" else 1.0
        want = [layer[k] * unit - (origin.alt if layer[f"{k}Reference"] == "AMSL" else 0.0)
                for k in ("lower", "upper")]
        assert limits(ours) == pytest.approx(want)
        assert ours.restriction == props["type"]
        english = [n["text"] for n in props["name"] if n["lang"].startswith("en")]
        assert ours.name.startswith(f"{props['identifier']} ({english[0]})")
        if member["type"] == "Point":
            assert member["extent"]["subType"] == "Circle"
            assert ours.entry["radius"] == member["extent"]["radius"]
        else:
            theirs = local_polygon(member["coordinates"], origin)
            assert union([ours]).symmetric_difference(theirs).area < 1e-3 * theirs.area
        windows = props.get("limitedApplicability")
        assert (ours.windows is None) == (windows is None)
    if name.startswith("UASGeoZones"):
        # LFPG-2: 2018-12-31T15:59:59Z..2019-12-31T15:59:59Z, ANY 16-17Z and SUN 10-12Z
        lfpg = [z for z in read.zones if z.identifier == "NFZ6547"]
        for when, count in {"2019-03-05T16:30Z": 2, "2019-03-05T11:00Z": 0,
                            "2019-03-03T11:00Z": 2, "2020-03-03T16:30Z": 0}.items():
            assert len(select(lfpg, parse_time(when))) == count, when
        assert {z.restriction for z in select(read.zones, ignore=("REQ_AUTHORISATION",))} == {
            "PROHIBITED"}  # ED-318's REQ_AUTHORIZATION is ED-269's REQ_AUTHORISATION


def test_openaip_ceilings():
    data = raw("openaip-openair-parser_circular-result.geojson.json")
    (feature,) = data["features"]
    lon, lat = feature["geometry"]["coordinates"][0][0]
    origin = Origin(lat, lon, 8.0)
    (ours,) = read_zone_file(REAL / "openaip-openair-parser_circular-result.geojson.json",
                             origin).zones
    upper, lower = feature["properties"]["upperCeiling"], feature["properties"]["lowerCeiling"]
    assert (upper["unit"], upper["referenceDatum"], lower["referenceDatum"]) == ("FT", "MSL",
                                                                                "GND")
    assert limits(ours) == pytest.approx((lower["value"] * FOOT,
                                          upper["value"] * FOOT - origin.alt))
    theirs = local_polygon(feature["geometry"]["coordinates"], origin)
    assert union([ours]).symmetric_difference(theirs).area < 1e-3 * theirs.area
    assert ours.name == "ED-R3 Geesthacht H24"


@pytest.mark.parametrize("name", ["zanppa-dronemap_rajoitukset.geojson",
                                  "zanppa-dronemap_valvottu.geojson"])
def test_plain_geojson_polygons_ground_to_unlimited(name):
    data = raw(name)
    origin = Origin(61.0, 25.0, 50.0)
    read = read_zone_file(REAL / name, origin)
    assert read.format == "GeoJSON"
    assert {z.identifier for z in read.zones} == {f["id"] for f in data["features"]}
    for feature in data["features"]:
        ours = [z for z in read.zones if z.identifier == feature["id"]]
        name = f"{feature['id']} ({feature['properties']['name']})"
        assert all(limits(z) == (0.0, math.inf) for z in ours)
        assert [z.name for z in ours] == [name] if len(ours) == 1 else [
            f"{name} part {k} of {len(ours)}" for k in range(1, len(ours) + 1)]
        theirs = local_polygon(feature["geometry"]["coordinates"], origin)
        assert union(ours).symmetric_difference(theirs).area < 1e-6 * theirs.area
        assert all(len(z.entry["polygon"]) <= 128 for z in ours)


def test_points_without_a_radius_are_refused_naming_the_feature():
    data = raw("zanppa-dronemap_lennatyspaikat.geojson")
    feature = data["features"][0]
    assert feature["geometry"]["type"] == "Point" and "radius" not in feature["properties"]
    with pytest.raises(ScenarioError, match=re.escape(
            f"zone {feature['id']}: radius: a Point zone needs a radius property (m)")):
        read_zone_file(REAL / "zanppa-dronemap_lennatyspaikat.geojson", Origin(61.0, 25.0, 50))


SWISS = "SwissGeozones_ED318_Testdaten.json"


@functools.cache
def _swiss_features() -> dict:
    return {f["properties"]["identifier"]: f for f in raw(SWISS)["features"]}


def _swiss(identifier: str) -> dict:
    return _swiss_features()[identifier]


def _region(half: float, reach: float = 3.0) -> Region:
    return Region(np.array([-half, -half, 0.0]), np.array([half, half, 120.0]), reach)


def test_swiss_dataset_near_zurich_keeps_every_zone_that_reaches_the_region():
    origin = Origin(47.397742, 8.545594, 488.0)
    region = _region(2000.0)
    read = read_zone_file(REAL / SWISS, origin, region)
    box = shapely.box(-2003.0, -2003.0, 2003.0, 2003.0)  # the region and its reach
    near = set()
    for feature in _swiss_features().values():
        rings = feature["geometry"]["coordinates"]
        lon0, lat0, lon1, lat1 = shapely.Polygon(rings[0]).bounds
        if lat0 > origin.lat + 0.05 or lat1 < origin.lat - 0.05 or lon0 > origin.lon + 0.07 \
                or lon1 < origin.lon - 0.07:
            continue  # wholly beyond a 2 km box (5.5 km, 5.3 km): not worth projecting
        if local_polygon(rings, origin).intersects(box):
            near.add(feature["properties"]["identifier"])
    assert near and near <= {z.identifier for z in read.zones}
    assert read.skipped > 1000 and read.skipped + len({z.identifier for z in read.zones}) == 1179
    for zone in read.zones:
        layer = _swiss(zone.identifier)["geometry"]["layer"]
        assert limits(zone)[0] == layer["lower"]  # every floor here is AGL
        assert zone.restriction == "REQ_AUTHORIZATION"


def test_swiss_holed_polygon_is_cut_into_simple_prisms_and_its_holes_stay_free():
    feature = _swiss("KTAG401")  # 2,391 vertices, 11 holes, 0-120 m AGL
    rings = feature["geometry"]["coordinates"]
    lon, lat = shapely.Polygon(rings[0]).centroid.coords[0]
    origin = Origin(lat, lon, 400.0)
    region = _region(4000.0)
    read = read_zone_file(REAL / SWISS, origin, region)
    ours = [z for z in read.zones if z.identifier == "KTAG401"]
    theirs = local_polygon(rings, origin)
    assert len(theirs.interiors) == 11 and theirs.is_valid
    box = shapely.box(-4003.0, -4003.0, 4003.0, 4003.0)
    grown = 1e-3  # m: the projections' difference
    for zone in ours:
        piece = shapely.Polygon(zone.entry["polygon"])
        assert piece.is_valid and not piece.interiors and len(piece.exterior.coords) <= 129
        assert theirs.buffer(grown).covers(piece.intersection(box))
    cover = union(ours)
    assert cover.buffer(1e-3).covers(theirs.intersection(box))  # never smaller
    free = [h for h in theirs.interiors if shapely.Polygon(h).intersects(box)]
    deep = [shapely.Polygon(h) for h in free]
    deep = [h for h in deep if h.exterior.distance(h.representative_point()) > grown]
    assert deep, "no hole deep enough to fly through"
    for hole in deep:
        assert not cover.covers(hole.representative_point())


def test_swiss_self_intersecting_ring_is_repaired_outward_with_a_warning():
    feature = _swiss("VBS_8-0")  # Ticino: its outer ring crosses itself
    rings = feature["geometry"]["coordinates"]
    assert not shapely.Polygon(rings[0]).is_valid
    lon, lat = shapely.Polygon(rings[0]).centroid.coords[0]
    origin = Origin(lat, lon, 300.0)
    read = read_zone_file(REAL / SWISS, origin, _region(3000.0))
    ours = union([z for z in read.zones if z.identifier == "VBS_8-0"])
    assert any("VBS_8-0" in w and "invalid outer ring" in w for w in read.warnings)
    outer = local_polygon(rings[:1], origin)
    # every region the ring encloses, by any reading: GEOS's own repair is covered
    assert ours.buffer(1e-3).covers(shapely.make_valid(outer))


def test_a_zone_skipped_outside_the_region_may_be_malformed(tmp_path):
    data = raw("interuss-dss_geo-awareness-che-1.ed269.json")
    data["features"][0]["geometry"][0]["lowerVerticalReference"] = "SFC"  # 100 km away
    lausanne = data["features"][2]["geometry"][0]["horizontalProjection"]["coordinates"][0]
    lausanne[1] = ["x", 46.5]  # a position that cannot be read, 80 km away
    path = tmp_path / "che.json"
    path.write_text(json.dumps(data))
    lon, lat = data["features"][1]["geometry"][0]["horizontalProjection"]["center"]
    read = read_zone_file(path, Origin(lat, lon, 700.0), _region(1500.0))
    assert read.skipped == 5 and read.skipped_faulty == 1
    assert {z.identifier for z in read.zones} == {"Flugplatz Reichenbach"}


def test_zurich_plan_with_the_swiss_dataset_summarises_what_it_skipped(tmp_path):
    scenario = tmp_path / "zurich.json"
    scenario.write_text(json.dumps({
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [-400, -400, 0], "max": [400, 400, 100]},
        "start": [-300, -300, 20], "goal": [300, 300, 30], "clearance": 2.0}))
    result = CliRunner().invoke(main, ["plan", str(scenario), "--airspace", str(REAL / SWISS),
                                       "-o", str(tmp_path / "z.plan")])
    assert result.exit_code == 0, result.output
    assert "more outside the region skipped unread" in result.stderr
