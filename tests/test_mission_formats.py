"""Mission files: read back by MAVSDK's and pymavlink's own readers, round trips, bad files."""

from __future__ import annotations

import json
import math
from dataclasses import astuple

import numpy as np
import pytest
from conftest import scene
from geographiclib.geodesic import Geodesic
from pymavlink import mavwp
from pymavlink.dialects.v20 import common as mavlink

from uavplan import parse_scenario, plan
from uavplan.mission.export import export_mission
from uavplan.mission.formats import MissionFileError, qgc_plan, read_mission, write_mission
from uavplan.mission.item import MissionItem, deg_to_e7
from uavplan.mission.model import Home, Mission
from uavplan.mission.settings import ExportSettings

# Files store the float-coordinate frames; MISSION_ITEM_INT uses the _INT ones.
INT_FRAME = {mavlink.MAV_FRAME_GLOBAL: mavlink.MAV_FRAME_GLOBAL_INT,
             mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}
SCENE = parse_scenario(scene(nfz=[
    {"center": [50, 50, 15], "radius": 12},
    {"center": [30, 70, 20], "radius": 8},
    {"center": [75, 40, 5], "radius": 6},
    {"center": [50, 50, 45], "radius": 6},  # above the first: overflown, so never a fence
]))


@pytest.fixture(scope="module")
def planned():
    result = plan(SCENE)
    assert result.feasible
    return result


def _export(planned, **settings):
    geofence = settings.pop("geofence", False)
    return export_mission(planned.path, SCENE, ExportSettings(**settings), geofence).mission


def _f32(value: float) -> float:
    return float(np.float32(value))


def _same_float(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _assert_same(ours: MissionItem, theirs, seq: int, float32: bool, file_frames: bool = True):
    """Every MISSION_ITEM_INT field equal; floats at float32 when the reader stores float32.

    With ``file_frames`` the reader reports the file's float frames (mission items);
    fence items are MAV_FRAME_GLOBAL on both sides.
    """
    cast = _f32 if float32 else float
    assert theirs.seq == seq
    if file_frames:  # files hold QGroundControl's float frames, never the _INT ones
        assert theirs.frame not in INT_FRAME.values()
    frame = INT_FRAME.get(theirs.frame, theirs.frame) if file_frames else theirs.frame
    assert frame == ours.frame
    mission_type = getattr(theirs, "mission_type", 0)  # pymavlink's MAVLink 1 items: MISSION
    assert (theirs.command, theirs.current, theirs.autocontinue, mission_type) == (
        ours.command, ours.current, ours.autocontinue, ours.mission_type)
    theirs_params = (theirs.param1, theirs.param2, theirs.param3, theirs.param4)
    for a, b in zip(ours.params, theirs_params, strict=True):
        assert _same_float(cast(a), b)
    x, y = (theirs.x, theirs.y) if float32 else (deg_to_e7(theirs.x), deg_to_e7(theirs.y))
    assert (x, y) == (ours.x, ours.y)
    assert cast(ours.z) == theirs.z


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
@pytest.mark.parametrize("end", ["rtl", "land", "loiter", "none"])
def test_mavsdk_imports_exactly_our_plan(planned, importers, tmp_path, firmware, end):
    mission = _export(planned, firmware=firmware, end=end, speed=4.5, geofence=True)
    assert mission.fence, "the scene has zones no leg flies over"
    path = tmp_path / "m.plan"
    write_mission(path, mission, SCENE)
    imported = importers[firmware].import_qgroundcontrol_mission(str(path))
    theirs = imported.mission_items
    if firmware == "ardupilot":  # MAVSDK puts ArduPilot's home at seq 0
        home, theirs = theirs[0], theirs[1:]
        assert (home.x, home.y) == (deg_to_e7(mission.home.lat), deg_to_e7(mission.home.lon))
        assert home.z == _f32(mission.home.alt)
    assert len(theirs) == len(mission.items)
    offset = 1 if firmware == "ardupilot" else 0
    for ours, item in zip(mission.items, theirs, strict=True):
        _assert_same(ours, item, ours.seq + offset, float32=True)
    assert len(imported.geofence_items) == len(mission.fence)
    for ours, item in zip(mission.fence, imported.geofence_items, strict=True):
        _assert_same(ours, item, ours.seq, float32=True, file_frames=False)


@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_pymavlink_loads_exactly_our_waypoints(planned, tmp_path, firmware):
    mission = _export(planned, firmware=firmware, speed=3.0)
    path = tmp_path / "m.waypoints"
    write_mission(path, mission, SCENE)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission.items) + 1
    home, *theirs = loader.wpoints
    assert (home.seq, home.current, home.frame, home.command) == (0, 1, 0, 16)
    assert (deg_to_e7(home.x), deg_to_e7(home.y), home.z) == (
        deg_to_e7(mission.home.lat), deg_to_e7(mission.home.lon), mission.home.alt)
    for ours, item in zip(mission.items, theirs, strict=True):
        _assert_same(ours, item, ours.seq + 1, float32=False)


def _key(mission: Mission):
    """Everything a mission holds, NaN made comparable."""
    def clean(item):
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v
                     for v in astuple(item))
    return ([clean(i) for i in mission.items], mission.home, [clean(i) for i in mission.fence],
            [clean(i) for i in mission.rally], mission.firmware, mission.vehicle,
            mission.cruise_speed, mission.hover_speed)


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
@pytest.mark.parametrize("firmware", ["ardupilot", "px4"])
def test_write_read_write_is_byte_identical(planned, tmp_path, suffix, firmware):
    mission = _export(planned, firmware=firmware, end="land", speed=6.0,
                      geofence=suffix == ".plan")
    first, second = tmp_path / f"a{suffix}", tmp_path / f"b{suffix}"
    write_mission(first, mission, SCENE)
    back = read_mission(first)
    write_mission(second, back, SCENE)
    assert first.read_bytes() == second.read_bytes()
    if suffix == ".plan":  # the plan holds everything the model does
        assert _key(back) == _key(mission)
    else:
        assert _key(back)[:2] == _key(mission)[:2]


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_latitude_and_longitude_survive_to_1e7_degree(tmp_path, suffix):
    rng = np.random.default_rng(11)
    lats = rng.integers(-900_000_000, 900_000_001, 300)
    lons = rng.integers(-1_800_000_000, 1_800_000_001, 300)
    lats[:4], lons[:4] = [-900_000_000, 900_000_000, -1, 0], [1_800_000_000, -1_800_000_000, 1, -7]
    items = [MissionItem(seq=k, frame=6, command=16, x=int(a), y=int(b), z=float(k) / 7)
             for k, (a, b) in enumerate(zip(lats, lons, strict=True))]
    mission = Mission(items=items, home=Home(lat=-33.8688197, lon=151.2092955, alt=12.5))
    path = tmp_path / f"m{suffix}"
    write_mission(path, mission, SCENE)
    back = read_mission(path)
    assert [(i.x, i.y, i.z) for i in back.items] == [(i.x, i.y, i.z) for i in items]
    assert back.home == mission.home


def test_geojson_draws_route_and_footprints_in_lon_lat(planned, tmp_path):
    mission = _export(planned)
    path = tmp_path / "m.geojson"
    write_mission(path, mission, SCENE)
    doc = json.loads(path.read_text())
    assert doc["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    route = doc["features"][kinds.index("route")]
    coords = route["geometry"]["coordinates"]
    assert route["geometry"]["type"] == "LineString"
    assert coords[0] == [round(mission.home.lon, 7), round(mission.home.lat, 7)]
    waypoints = [i for i in mission.items if i.command == mavlink.MAV_CMD_NAV_WAYPOINT]
    for item in waypoints:
        assert [round(item.lon, 7), round(item.lat, 7)] in coords
    alts = route["properties"]["altitude_m_above_home"]
    assert alts[0] == 0.0 and len(alts) == len(coords)
    assert kinds.count("nfz") == SCENE.nfz_count
    for feature in (f for f, k in zip(doc["features"], kinds, strict=True) if k == "nfz"):
        ring = np.array(feature["geometry"]["coordinates"][0])
        assert (ring[0] == ring[-1]).all() and len(ring) > 16
        area2 = np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
        assert area2 > 0  # counter-clockwise exterior ring (RFC 7946 right-hand rule)
        zone = feature["properties"]["nfz"]
        center = SCENE.nfz_centers[zone]
        assert feature["properties"]["bottom_m_above_origin"] == center[2] - SCENE.nfz_radii[zone]
        middle = ring[:-1].mean(axis=0)
        for lon, lat in ring[:-1]:
            s12 = Geodesic.WGS84.Inverse(middle[1], middle[0], lat, lon)["s12"]
            assert abs(s12 - SCENE.nfz_radii[zone]) < 0.05


GOOD_PLAN = {
    "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
    "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15,
                "hoverSpeed": 5, "plannedHomePosition": [47.39, 8.54, 488],
                "items": [{"type": "SimpleItem", "autoContinue": True, "command": 22,
                           "doJumpId": 1, "frame": 3,
                           "params": [0, 0, 0, None, 47.3977, 8.5456, 10]}]},
}


def _plan_with(**mission_changes):
    data = json.loads(json.dumps(GOOD_PLAN))
    data["mission"].update(mission_changes)
    return json.dumps(data)


def _bad_item(**changes):
    item = {**GOOD_PLAN["mission"]["items"][0], **changes}
    return _plan_with(items=[GOOD_PLAN["mission"]["items"][0], item])


BAD_FILES = [
    (".plan", "", "file is empty"),
    (".plan", '{"fileType": "Plan",\n "mission": ', "not valid JSON"),
    (".plan", json.dumps({**GOOD_PLAN, "fileType": "Mission"}), "fileType"),
    (".plan", json.dumps({"fileType": "Plan"}), "mission: missing required key"),
    (".plan", _plan_with(plannedHomePosition="home"), "mission.plannedHomePosition"),
    (".plan", _plan_with(items={}), "mission.items: expected a list"),
    (".plan", _bad_item(params=[0, 0, 0, 0, 47, 8]), "mission.items[1].params"),
    (".plan", _bad_item(params=[0, 0, 0, 0, 95, 8, 10]), "latitude 95"),
    (".plan", _bad_item(type="ComplexItem"), "mission.items[1].type"),
    (".plan", _bad_item(command="22"), "mission.items[1].command: expected an integer"),
    (".plan", _bad_item(autoContinue=1), "mission.items[1].autoContinue"),
    (".waypoints", "QGC WPL 100\n", "line 1: expected 'QGC WPL 110'"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\n", "line 2: expected 12"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n"
                   "1\t0\t3\t16\t0\t0\t0\t0\tnorth\t8\t10\t1\n", "line 3: latitude 'north'"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n"
                   "2\t0\t3\t16\t0\t0\t0\t0\t47\t8\t10\t1\n", "line 3: seq 2, expected 1"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n"
                   "1\t0\t3\t16.5\t0\t0\t0\t0\t47\t8\t10\t1\n", "line 3: command '16.5'"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n"
                   "1\t0\t3\t16\t0\t0\t0\t0\t47\t181\t10\t1\n", "line 3: 181.0 is outside"),
    (".kml", "<kml/>", "unknown mission format '.kml'"),
]

# issue 9: every field to the wire format's range before anything checks or sends it
_ROW0 = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\t488\t1\n"


def _row(seq=1, current=0, frame=3, command=16, p1="0", lat="47", lon="8", alt="10", auto=1):
    return f"{seq}\t{current}\t{frame}\t{command}\t{p1}\t0\t0\t0\t{lat}\t{lon}\t{alt}\t{auto}\n"


def _raw_plan(old: str, new: str, **mission_changes) -> str:
    text = _plan_with(**mission_changes)
    assert old in text
    return text.replace(old, new, 1)


_ITEM = GOOD_PLAN["mission"]["items"][0]
BAD_FILES += [
    (".plan", _raw_plan("[47.39, 8.54, 488]", "[NaN, 8.54, 488]"),
     "mission.plannedHomePosition: latitude and longitude must be numbers"),
    (".plan", _plan_with(plannedHomePosition=[47.39, 8.54, None]),
     "mission.plannedHomePosition: altitude nan m AMSL is outside"),
    (".plan", _plan_with(plannedHomePosition=[95, 8.54, 488]), "latitude 95 is outside"),
    (".plan", _plan_with(plannedHomePosition=[47, 200, 488]), "longitude 200 is outside"),
    (".plan", _bad_item(params=[0, 0, 0, 0, None, 8.5, 10]),
     "mission.items[1].params: latitude and longitude must be numbers"),
    (".plan", _bad_item(params=[0, 0, 0, 0, 47.1, 8.5, None]),
     "mission.items[1].params[6]: altitude must be a finite number"),
    (".plan", _bad_item(params=[0, 0, 0, 0, 47.1, 8.5, 1e7]), "params[6]: altitude 1e+07"),
    (".plan", _bad_item(command=70000), "mission.items[1].command: 70000 is outside 0..65535"),
    (".plan", _bad_item(command=-1), "mission.items[1].command: -1 is outside 0..65535"),
    (".plan", _bad_item(frame=300), "mission.items[1].frame: 300 is outside 0..255"),
    (".plan", _bad_item(params=[1e39, 0, 0, 0, 47, 8, 10]), "params[0]: 1e+39 does not fit"),
    (".plan", _raw_plan("[0, 0, 0, null, 47.3977", "[Infinity, 0, 0, null, 47.3977"),
     "mission.items[0].params[0]: inf does not fit a float32"),
    (".plan", _raw_plan('"command": 22', '"command": ' + "2" * 400),
     "mission.items[0].command: a 400-digit integer is far out of range"),
    (".plan", _raw_plan('"command": 22', '"command": 22, "command": 16'),
     "command: duplicate key"),
    (".plan", _plan_with(items=[_ITEM] * 65535),
     "mission.items: 65535 items, more than the 65534"),
    (".plan", json.dumps({k: v for k, v in GOOD_PLAN.items() if k != "version"}),
     "version: missing required key"),
    (".plan", json.dumps({**GOOD_PLAN, "version": 2}), "version: version 2 is not supported"),
    (".plan", _plan_with(version=1), "mission.version: version 1 is not supported"),
    (".plan", json.dumps({**GOOD_PLAN, "geoFence": {"polygon": [], "version": 1}}),
     "geoFence.version: version 1 is not supported"),
    (".plan", _plan_with(cruiseSpeed=None), "mission.cruiseSpeed: expected a number, got null"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t95\t8\t488\t1\n",
     "line 2: home latitude 95 is outside"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t200\t488\t1\n",
     "line 2: home longitude 200 is outside"),
    (".waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47\t8\tnan\t1\n",
     "line 2: altitude 'nan' is not finite"),
    (".waypoints", _ROW0 + _row(lat="nan"), "line 3: latitude 'nan' is not finite"),
    (".waypoints", _ROW0 + _row(command=70000), "line 3: command 70000 is outside 0..65535"),
    (".waypoints", _ROW0 + _row(command=-1), "line 3: command -1 is outside 0..65535"),
    (".waypoints", _ROW0 + _row(command="7" * 5000), "line 3: command 7777"),
    (".waypoints", _ROW0 + _row(frame=256), "line 3: frame 256 is outside 0..255"),
    (".waypoints", _ROW0 + _row(current=2), "line 3: current 2 is outside 0..1"),
    (".waypoints", _ROW0 + _row(auto=5), "line 3: autocontinue 5 is outside 0..1"),
    (".waypoints", _ROW0 + _row(p1="inf"), "line 3: param1 inf does not fit a float32"),
    (".waypoints", _ROW0 + _row(p1="1e39"), "line 3: param1 1e+39 does not fit a float32"),
    (".waypoints", _ROW0 + _row(alt="1e7"), "line 3: altitude 1e+07 is outside"),
    (".waypoints", _ROW0 + "".join(_row(seq=k) for k in range(1, 65536)),
     "line 65537: seq 65535 is outside 0..65534"),
]


@pytest.mark.parametrize(("suffix", "text", "fragment"), BAD_FILES)
def test_malformed_files_raise_one_line_naming_the_fault(tmp_path, suffix, text, fragment):
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(MissionFileError) as caught:
        read_mission(path)
    message = str(caught.value)
    assert fragment in message and str(path) in message
    assert "\n" not in message
    assert caught.value.exit_code == 2


def test_good_plan_reads_into_the_model():
    mission = qgc_plan.loads(json.dumps(GOOD_PLAN), "x.plan")
    (item,) = mission.items
    assert (item.frame, item.command, item.x, item.y, item.z) == (6, 22, 473977000, 85456000, 10)
    assert math.isnan(item.param4) and item.current == 1
    assert mission.home == Home(47.39, 8.54, 488.0)
    assert (mission.firmware, mission.vehicle) == ("px4", "multirotor")


def test_polygon_fences_and_rally_points_round_trip_and_match_mavsdk(importers, tmp_path):
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    corners = [(473970000, 85450000), (473990000, 85450000), (473990000, 85470000)]
    fence = [MissionItem(seq=k, frame=mavlink.MAV_FRAME_GLOBAL, command=vertex,
                         current=int(k == 0), autocontinue=0, param1=3.0, x=x, y=y,
                         mission_type=mavlink.MAV_MISSION_TYPE_FENCE)
             for k, (x, y) in enumerate(corners)]
    fence.append(MissionItem(seq=3, frame=mavlink.MAV_FRAME_GLOBAL,
                             command=mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, autocontinue=0,
                             param1=150.0, x=473980000, y=85460000,
                             mission_type=mavlink.MAV_MISSION_TYPE_FENCE))
    rally = [MissionItem(seq=0, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                         command=mavlink.MAV_CMD_NAV_RALLY_POINT, current=1, autocontinue=0,
                         x=473975000, y=85455000, z=20.0,
                         mission_type=mavlink.MAV_MISSION_TYPE_RALLY)]
    takeoff = MissionItem(seq=0, frame=6, command=22, current=1, x=473977000, y=85456000, z=10)
    mission = Mission(items=[takeoff], home=Home(47.3977, 8.5456, 488.0), fence=fence,
                      rally=rally, firmware="px4")
    path = tmp_path / "fence.plan"
    write_mission(path, mission, SCENE)
    doc = json.loads(path.read_text())["geoFence"]
    assert len(doc["polygons"]) == 1 and doc["polygons"][0]["inclusion"] is True
    assert len(doc["circles"]) == 1 and doc["circles"][0]["circle"]["radius"] == 150.0
    back = read_mission(path)
    assert _key(back) == _key(mission)
    imported = importers["px4"].import_qgroundcontrol_mission(str(path))
    assert len(imported.geofence_items) == len(fence)
    for ours, item in zip(fence, imported.geofence_items, strict=True):
        _assert_same(ours, item, ours.seq, float32=True, file_frames=False)
    (theirs_rally,) = imported.rally_items
    _assert_same(rally[0], theirs_rally, 0, float32=True)


@pytest.mark.parametrize("command", ["check", "check-flight"])
def test_a_waypoints_file_without_home_is_named(command, tmp_path, write_scene):
    """Only the header: one line naming the file (it said "the mission has no home
    position" without saying which file)."""
    from pathlib import Path

    from click.testing import CliRunner

    from uavplan.cli import main

    empty = tmp_path / "header-only.waypoints"
    empty.write_text("QGC WPL 110\n")
    scenario = str(write_scene(scene()))
    args = (["check", str(empty), scenario] if command == "check" else
            ["check-flight", str(Path(__file__).parent / "flightlogs" / "clean.tlog"),
             scenario, "--mission", str(empty)])
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, result.output
    assert result.stderr == (f"uavplan: error: {empty}: the mission has no home position (a"
                             " .waypoints file holds it in row 0): relative altitudes are"
                             " undefined\n")
