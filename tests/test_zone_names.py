"""Zone names: a scenario zone's ``name`` and a zone file's identifiers in every message
that names a zone (``nfz[1] "CHE-IRC-002 (Crane)"``), and unnamed zones exactly as before."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import scene

from uavplan.cli import main
from uavplan.core.errors import ScenarioError
from uavplan.mission.build import build_mission
from uavplan.mission.export import export_mission
from uavplan.mission.formats import geojson
from uavplan.mission.safety import ensure_safe
from uavplan.mission.settings import ExportSettings
from uavplan.world.geodesy import local2geodetic
from uavplan.world.scenario import MAX_ZONE_NAME, Origin, load_scenario, parse_scenario, zone_label
from uavplan.world.zonefiles import read_airspace, zone_name

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
IRCHEL = ROOT / "missions" / "irchel-park.json"
ED269 = ROOT / "missions" / "airspace" / "irchel-ed269.json"
ORIGIN = Origin(47.397742, 8.545594, 488.0)
# names for some of irchel-park's zones; the others stay unnamed
NAMES = {0: "Hangar, north", 2: "CHE-IRC-002 (Irchel concert)", 4: "Mast 4"}


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def named_irchel(tmp_path: Path) -> Path:
    data = json.loads(IRCHEL.read_text())
    for i, name in NAMES.items():
        data["nfz"][i]["name"] = name
    path = tmp_path / "irchel-named.json"
    path.write_text(json.dumps(data))
    return path


def with_names(text: str) -> str:
    """The golden text of an unnamed run with the named zones' labels."""
    for i, name in NAMES.items():
        text = text.replace(f"nfz[{i}]", f'nfz[{i}] "{name}"')
    return text


def lon_lat(x: float, y: float) -> list[float]:
    lat, lon, _ = local2geodetic(np.array([[x, y, 0.0]]), ORIGIN)[0]
    return [float(lon), float(lat)]


def circle(x: float, y: float, radius: float = 5.0) -> dict:
    return {"uomDimensions": "M", "lowerLimit": 0, "lowerVerticalReference": "AGL",
            "upperLimit": 30, "upperVerticalReference": "AGL",
            "horizontalProjection": {"type": "Circle", "center": lon_lat(x, y),
                                     "radius": radius}}


def square(x: float, y: float, half: float = 3.0) -> list:
    ring = [lon_lat(x + dx, y + dy) for dx, dy in
            ((-half, -half), (half, -half), (half, half), (-half, half), (-half, -half))]
    return [ring]


# --- labels and validation ---------------------------------------------------------------

def test_a_label_is_the_index_alone_without_a_name():
    assert zone_label(3) == "nfz[3]"
    assert zone_label(3, (None,) * 5) == "nfz[3]"
    assert zone_label(1, (None, "Crane")) == 'nfz[1] "Crane"'


def test_scenario_zones_keep_their_names_in_order_and_round_trip():
    nfz = [{"center": [50, 50, 15], "radius": 12, "name": "Barn"},
           {"shape": "cylinder", "center": [20, 80], "radius": 5},
           {"shape": "prism", "polygon": [[70, 10], [90, 10], [80, 30]], "ceiling": 30,
            "name": "Tower (east)"}]
    s = parse_scenario(scene(nfz=nfz))
    assert s.zone_names == ("Barn", None, "Tower (east)")
    assert [s.zone_label(i) for i in range(3)] == ['nfz[0] "Barn"', "nfz[1]",
                                                   'nfz[2] "Tower (east)"']
    data = s.to_dict()
    assert [z.get("name") for z in data["nfz"]] == ["Barn", None, "Tower (east)"]
    assert "name" not in data["nfz"][1]
    again = parse_scenario(json.loads(json.dumps(data)))
    assert again.zone_names == s.zone_names
    assert again.to_dict() == data


def test_unnamed_scenarios_have_no_names_and_an_unchanged_dict():
    s = parse_scenario(scene())
    assert s.zone_names == (None,)
    assert s.to_dict()["nfz"] == s.zones.to_dicts()


def test_zone_file_names_survive_to_dict(tmp_path):
    s = load_scenario(ROOT / "missions" / "irchel-airspace.json")
    assert s.zone_names[0] is None  # the scenario's own sphere
    assert s.zone_names[1:4] == ("CHE-IRC-001 (Irchel hospital helipad)",
                                 "CHE-IRC-002 (Crane)",
                                 "CHE-IRC-003 (Open-air concerts (Wednesdays and Saturdays in"
                                 " July))")
    data = s.to_dict()
    again = parse_scenario(json.loads(json.dumps(data)))
    assert again.zone_names == s.zone_names and again.nfz_count == s.nfz_count


@pytest.mark.parametrize(("name", "fault"), [
    ("", "nfz[0].name: must not be empty"),
    ("   ", "nfz[0].name: must not be empty"),
    (None, "nfz[0].name: expected a string, got null"),
    (7, "nfz[0].name: expected a string, got"),
    (["a"], "nfz[0].name: expected a string, got"),
    ("x" * (MAX_ZONE_NAME + 1), f"nfz[0].name: {MAX_ZONE_NAME + 1} characters, more than the"
                                f" largest accepted, {MAX_ZONE_NAME}"),
    ("two\nlines", "nfz[0].name: holds a line break"),
])
def test_a_bad_name_is_exit_2_with_one_line(write_scene, tmp_path, name, fault):
    path = write_scene(scene(nfz=[{"center": [50, 50, 15], "radius": 12, "name": name}]))
    with pytest.raises(ScenarioError, match="nfz\\[0\\].name"):
        load_scenario(path)
    result = run("plan", path, "-q", "-o", tmp_path / "m.plan")
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"uavplan: error: {path}: ") and fault in line, line
    assert result.stdout == "" and not (tmp_path / "m.plan").exists()


def test_the_longest_name_is_accepted(write_scene):
    name = "x" * MAX_ZONE_NAME
    s = load_scenario(write_scene(scene(nfz=[{"center": [50, 50, 15], "radius": 12,
                                              "name": name}])))
    assert s.zone_names == (name,)


# --- names from zone files ---------------------------------------------------------------

def test_ed269_zones_are_named_by_identifier_and_name(tmp_path):
    zones = {"features": [
        {"identifier": "CHE-IRC-002", "name": "Irchel concert", "restriction": "PROHIBITED",
         "geometry": [circle(20, 20)]},
        {"identifier": "CHE-IRC-009", "restriction": "PROHIBITED",
         "geometry": [circle(40, 20), circle(60, 20), circle(80, 20)]},
        {"name": "Only a name", "geometry": [circle(20, 60)]},
        {"geometry": [circle(40, 60)]},
        {"identifier": "SAME", "name": "SAME", "geometry": [circle(60, 60)]},
        {"identifier": "A  \n  B", "name": "x" * 300, "geometry": [circle(80, 60),
                                                                    circle(80, 80)]},
    ]}
    path = tmp_path / "zones.json"
    path.write_text(json.dumps(zones))
    names = [z.name for z in read_airspace(path, ORIGIN)]
    assert names[:7] == ["CHE-IRC-002 (Irchel concert)", "CHE-IRC-009 volume 1 of 3",
                         "CHE-IRC-009 volume 2 of 3", "CHE-IRC-009 volume 3 of 3",
                         "Only a name", None, "SAME"]
    long = names[7:]
    assert all(len(n) == MAX_ZONE_NAME and n.startswith("A B (xxx") for n in long)
    assert [n.rsplit("...", 1)[1] for n in long] == [" volume 1 of 2", " volume 2 of 2"]
    # every name is one a scenario accepts
    s = parse_scenario(scene(bounds={"min": [0, 0, 0], "max": [100, 100, 40]},
                             start=[5, 95, 10], goal=[95, 40, 20], nfz=[]),
                       source=str(tmp_path / "s.json"), airspace=(str(path),))
    assert s.zone_names == tuple(names)


def test_geojson_features_are_named_by_id_then_identifier_and_name(tmp_path):
    def feature(x, y, props, **top):
        return {"type": "Feature", **top, "properties": {"radius": 4, **props},
                "geometry": {"type": "Point", "coordinates": lon_lat(x, y)}}
    zones = {"type": "FeatureCollection", "features": [
        feature(20, 20, {"identifier": "OP-1", "name": "Mast"}, id="feature-7"),
        feature(40, 20, {"identifier": "OP-2", "name": "Mast"}),
        feature(60, 20, {}, id=12),
        feature(80, 20, {"name": "Trees"}),
        feature(20, 60, {}),
        feature(40, 60, {"identifier": "OP-6"}, id=True),  # a boolean is no id
        {"type": "Feature", "properties": {"identifier": "OP-7"},
         "geometry": {"type": "MultiPolygon", "coordinates": [square(60, 60),
                                                              square(80, 60)]}},
    ]}
    path = tmp_path / "zones.geojson"
    path.write_text(json.dumps(zones))
    assert [z.name for z in read_airspace(path, ORIGIN)] == [
        "feature-7 (Mast)", "OP-2 (Mast)", "12", "Trees", None, "OP-6",
        "OP-7 polygon 1 of 2", "OP-7 polygon 2 of 2"]


def test_zone_name_builds_a_readable_label():
    assert zone_name("CHE-IRC-002", "Irchel concert") == "CHE-IRC-002 (Irchel concert)"
    assert zone_name("CHE-IRC-002", None, 1, 2) == "CHE-IRC-002 volume 2 of 2"
    assert zone_name(None, None) is None
    assert zone_name(" ", "") is None
    assert zone_name("a\x00b", None) == "a\\x00b"


# --- messages ----------------------------------------------------------------------------

def test_check_names_the_named_zones_and_nothing_else_changes(tmp_path, monkeypatch):
    """The golden straight-line check against irchel-park with three zones named: the
    golden text, byte for byte, with those zones' names after their index."""
    monkeypatch.chdir(ROOT)
    result = run("check", "tests/golden/straight-line.waypoints", named_irchel(tmp_path))
    assert result.exit_code == 4
    expected = with_names((GOLDEN / "check-straight-line.txt").read_text())
    assert expected != (GOLDEN / "check-straight-line.txt").read_text()
    assert result.stdout == expected
    assert 'nfz[2] "CHE-IRC-002 (Irchel concert)", leg seq 0 -> seq 1)' in result.stdout


def test_check_flight_names_the_named_zones_and_nothing_else_changes(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = run("check-flight", "tests/flightlogs/nfz.tlog", named_irchel(tmp_path))
    assert result.exit_code == 4
    golden = (GOLDEN / "check-flight-nfz-tlog.txt").read_text()
    assert result.stdout == with_names(golden) != golden
    assert 'nfz[4] "Mast 4": min clearance' in result.stdout
    assert 'UNSAFE track enters nfz[0] "Hangar, north" at t=' in result.stdout


def test_check_and_check_flight_name_the_zone_file_zones(monkeypatch):
    monkeypatch.chdir(ROOT)
    checked = run("check", "tests/golden/straight-line.waypoints",
                  "missions/irchel-airspace.json")
    assert checked.exit_code == 4
    first = checked.stdout.splitlines()[0]
    assert 'min clearance 0.000 m (nfz[1] "CHE-IRC-001 (Irchel hospital helipad)", leg' \
        in first
    assert ('UNSAFE leg seq 0 -> seq 1: clearance 1.835 m to nfz[2] "CHE-IRC-002 (Crane)",'
            " 3.5 m required") in checked.stdout.splitlines()
    flown = run("check-flight", "tests/flightlogs/clean.tlog", "missions/irchel-park.json",
                "--airspace", "missions/airspace/irchel-ed269.json")
    assert flown.exit_code == 4
    lines = flown.stdout.splitlines()
    assert any(x.startswith('nfz[9] "CHE-IRC-002 (Crane)": min clearance -11.697 m')
               for x in lines)
    assert any(x.startswith("nfz[7]: min clearance") for x in lines)  # the scenario's own
    assert 'UNSAFE track enters nfz[9] "CHE-IRC-002 (Crane)" at t=22.8 s' in flown.stdout
    assert 'track enters nfz[9] "CHE-IRC-002 (Crane)"' in flown.stderr


def test_plan_names_a_zone_that_blocks_the_climb(write_scene, tmp_path):
    under = scene(start=[10, 10, 30], nfz=[{"center": [10, 10, 12], "radius": 5,
                                             "name": "Barn"}])
    result = run("plan", write_scene(under), "-q", "-o", tmp_path / "m.plan")
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert 'nfz[0] "Barn" blocks the climb from the ground to the start' in line


def test_plan_names_a_zone_holding_the_start(write_scene, tmp_path):
    inside = scene(start=[50, 50, 20], nfz=[{"center": [50, 50, 15], "radius": 12,
                                              "name": "Barn"}])
    result = run("plan", write_scene(inside), "-q")
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.endswith('start: [50, 50, 20] is inside nfz[0] "Barn" (radius 12 m'
                         " + clearance 1 m)")


def test_plan_names_the_zones_a_zone_file_adds(write_scene, tmp_path):
    zones = {"features": [{"identifier": "T-1", "name": "Crane",
                           "geometry": [circle(10, 10, 3)]}]}
    zone_file = tmp_path / "zones.json"
    zone_file.write_text(json.dumps(zones))
    under = scene(start=[10, 10, 35])
    result = run("plan", write_scene(under), "-q", "--airspace", zone_file, "-o",
                 tmp_path / "m.plan")
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert 'nfz[1] "T-1 (Crane)" blocks the climb from the ground to the start' in line


def test_fence_warning_and_geojson_carry_the_names():
    s0 = parse_scenario(json.loads(IRCHEL.read_text()))
    under_leg = {"center": [150.0, 150.0, 0.0], "radius": 3.0, "name": "Shed"}
    nfz = [{**z, "name": f"zone {i}"} if i % 2 else z for i, z in enumerate(s0.to_dict()["nfz"])]
    s = parse_scenario({**s0.to_dict(), "nfz": [*nfz, under_leg]})
    path = np.array([[20, 20, 10], [20, 20, 75], [380, 370, 75], [380, 370, 20]], float)
    exported = export_mission(path, s, ExportSettings(), geofence=True)
    assert s.nfz_count - 1 in exported.fence_skipped
    (warning,) = [w for w in exported.warnings() if "not exported" in w]
    assert warning.endswith(", ".join(s.zone_label(i) for i in exported.fence_skipped))
    assert f'nfz[{s.nfz_count - 1}] "Shed"' in warning
    features = json.loads(geojson.dumps(exported.mission, s))["features"]
    zones = [f["properties"] for f in features if f["properties"]["kind"] == "nfz"]
    assert [z.get("name") for z in zones] == list(s.zone_names)
    (note,) = ensure_safe(build_mission(path, s, ExportSettings(end="rtl")), s).notes
    assert 'its line home passes over nfz[0], nfz[1] "zone 1", nfz[2]' in note
    plain = json.loads(geojson.dumps(exported.mission, s0))["features"]
    assert not any("name" in f["properties"] for f in plain if f["properties"]["kind"] == "nfz")
