"""What firmwares make of a mission's altitudes (issue 15, items 6 and 7), as `check`
replays a foreign file and as the exporter must never write it.

- LAND: a copter lands where it is, descending to the ground whatever the item's
  altitude (ArduCopter ModeAuto::do_land, PX4's land).
- Altitude 0: ArduCopter reads a NAV_WAYPOINT (or LOITER) altitude of 0 as "keep the
  current altitude" (ModeAuto::loc_from_cmd, "use default altitude if not provided in
  cmd"); PX4 takes it as 0 m above home (MissionBlock::get_absolute_altitude_for_item).
- TAKEOFF: ArduCopter climbs at least 1 m from the ground (ModeAuto::takeoff_start),
  PX4 at least MIS_TAKEOFF_ALT, 2.5 m by default (Mission::calculate_takeoff_altitude).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from click.testing import CliRunner
from conftest import scene

from uavplan.cli import main
from uavplan.mission.build import ExportSettings, build_mission
from uavplan.mission.formats import read_mission
from uavplan.mission.safety import flown_route
from uavplan.world.scenario import parse_scenario

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
TAKEOFF, WAYPOINT, LAND = 22, 16, 21


def _lat_lon(east: float, north: float) -> tuple[float, float]:
    """Degrees about ORIGIN for (east, north) m: a few cm off over 100 m, enough here."""
    return (ORIGIN["lat"] + north / 111_200.0,
            ORIGIN["lon"] + east / (111_320.0 * math.cos(math.radians(ORIGIN["lat"]))))


def _waypoints(path: Path, rows: list[tuple[int, float, float, float]]) -> Path:
    """A Mission Planner file: home at the origin, then (command, east, north, alt rel)."""
    lines = ["QGC WPL 110",
             f"0\t1\t0\t16\t0\t0\t0\t0\t{ORIGIN['lat']:.7f}\t{ORIGIN['lon']:.7f}\t488.0\t1"]
    for seq, (command, east, north, alt) in enumerate(rows, start=1):
        lat, lon = _lat_lon(east, north)
        lines.append(f"{seq}\t0\t3\t{command}\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t{alt}\t1")
    path.write_text("\n".join(lines) + "\n")
    return path


def _plan_file(path: Path, rows: list[tuple[int, float, float, float]], firmware: int) -> Path:
    """The same mission as a QGC .plan of ``firmware`` (MAV_AUTOPILOT: 3 ArduPilot, 12 PX4,
    0 generic)."""
    items = []
    for seq, (command, east, north, alt) in enumerate(rows):
        lat, lon = _lat_lon(east, north)
        items.append({"type": "SimpleItem", "autoContinue": True, "command": command,
                      "doJumpId": seq + 1, "frame": 3, "params": [0, 0, 0, 0, lat, lon, alt]})
    path.write_text(json.dumps({
        "fileType": "Plan", "version": 1, "groundStation": "test",
        "mission": {"version": 2, "firmwareType": firmware, "vehicleType": 2,
                    "cruiseSpeed": 15, "hoverSpeed": 5, "items": items,
                    "plannedHomePosition": [ORIGIN["lat"], ORIGIN["lon"], 488.0]},
        "geoFence": {"version": 2, "circles": [], "polygons": []},
        "rallyPoints": {"version": 2, "points": []}}))
    return path


def _scenario(path: Path, zone: dict) -> Path:
    path.write_text(json.dumps(scene(origin=ORIGIN, bounds={"min": [-10, -10, 0],
                                                            "max": [110, 110, 60]},
                                     start=[0, 0, 10], goal=[100, 0, 10], nfz=[zone])))
    return path


def _check(mission: Path, scenario: Path):
    return CliRunner().invoke(main, ["check", str(mission), str(scenario)])


def test_a_land_high_over_a_zone_descends_through_it(tmp_path):
    """LAND at 25 m over a 0-10 m zone: the copter descends to the ground through it
    (the replay stopped the descent at the item's 25 m: exit 0)."""
    scenario = _scenario(tmp_path / "s.json", {"shape": "cylinder", "center": [50, 50],
                                               "radius": 5, "floor": 0, "ceiling": 10})
    mission = _waypoints(tmp_path / "m.waypoints", [(TAKEOFF, 0, 0, 30), (WAYPOINT, 50, 50, 25),
                                                    (LAND, 50, 50, 25)])
    result = _check(mission, scenario)
    assert result.exit_code == 4, result.output
    assert "UNSAFE leg seq 2 (approach) -> seq 2: enters nfz[0]" in result.output
    route = flown_route(read_mission(mission), parse_scenario(json.loads(scenario.read_text())))
    assert route.points[-1][2] == 0.0  # on the ground, not at 25 m


def test_a_land_ends_on_the_lower_of_home_and_the_scenario_ground(tmp_path):
    """A file whose home is 3 m below the origin: its LAND descends to home's height."""
    scenario = _scenario(tmp_path / "s.json", {"center": [50, 50, 40], "radius": 2})
    mission = _waypoints(tmp_path / "m.waypoints", [(TAKEOFF, 0, 0, 30), (LAND, 50, 0, 5)])
    text = mission.read_text().replace("\t488.0\t1", "\t485.0\t1", 1)
    mission.write_text(text)
    route = flown_route(read_mission(mission), parse_scenario(json.loads(scenario.read_text())))
    assert route.points[-1][2] == -3.0


ZONE_22_45 = {"shape": "cylinder", "center": [50, 50], "radius": 5, "floor": 22, "ceiling": 45}
LEVEL_AT_0 = [(TAKEOFF, 0, 0, 30), (WAYPOINT, 10, 50, 30), (WAYPOINT, 90, 50, 0.0),
              (LAND, 90, 50, 0.0)]


def test_an_ardupilot_waypoint_at_altitude_0_keeps_the_current_altitude(tmp_path):
    """At 30 m, a waypoint at altitude 0 beyond a 22-45 m zone: ArduCopter flies level at
    30 m through the zone (taken literally, the leg dives under it, 4.8 m clear)."""
    scenario = _scenario(tmp_path / "s.json", ZONE_22_45)
    mission = _waypoints(tmp_path / "m.waypoints", LEVEL_AT_0)
    result = _check(mission, scenario)
    assert result.exit_code == 4, result.output
    assert "UNSAFE leg seq 1 -> seq 2: enters nfz[0]" in result.output
    route = flown_route(read_mission(mission), parse_scenario(json.loads(scenario.read_text())))
    assert route.points[4][2] == 30.0  # seq 2 at the current altitude
    # an altitude under 1 cm is 0 cm to ArduPilot (int32 of z * 100), 1 cm is not
    for alt, flown in ((0.004, 30.0), (-0.009, 30.0), (0.01, 0.01)):
        rows = [*LEVEL_AT_0[:2], (WAYPOINT, 90, 50, alt)]
        again = flown_route(read_mission(_waypoints(tmp_path / "a.waypoints", rows)),
                            parse_scenario(json.loads(scenario.read_text())))
        assert abs(again.points[-1][2] - flown) < 1e-6


def test_px4_flies_altitude_0_literally_and_a_generic_file_cannot_be_verified(tmp_path):
    scenario = _scenario(tmp_path / "s.json", ZONE_22_45)
    px4 = _check(_plan_file(tmp_path / "px4.plan", LEVEL_AT_0, 12), scenario)
    assert px4.exit_code == 0, px4.output  # 30 m -> 0 m dives under the zone, 4.8 m clear
    ardupilot = _check(_plan_file(tmp_path / "ap.plan", LEVEL_AT_0, 3), scenario)
    assert ardupilot.exit_code == 4, ardupilot.output
    generic = _check(_plan_file(tmp_path / "generic.plan", LEVEL_AT_0, 0), scenario)
    assert generic.exit_code == 4, generic.output
    assert ("UNSAFE seq 2: altitude 0 means 'keep the current altitude' to ArduPilot and 0 m"
            " to PX4, and the file names neither firmware") in generic.output


def test_a_takeoff_climbs_at_least_the_firmwares_least_height(tmp_path):
    scenario = parse_scenario(scene(origin=ORIGIN))
    rows = [(TAKEOFF, 0, 0, 0.5), (WAYPOINT, 50, 0, 10)]
    for firmware, top in ((3, 1.0), (12, 2.5)):
        route = flown_route(read_mission(_plan_file(tmp_path / "t.plan", rows, firmware)),
                            scenario)
        assert abs(route.points[1][2] - top) < 1e-6  # the climb's top
    generic = flown_route(read_mission(_plan_file(tmp_path / "g.plan", rows, 0)), scenario)
    assert any("takeoff to less than 2.5 m" in line for line in generic.unverified)


def test_the_exporter_never_writes_an_altitude_a_firmware_reinterprets(tmp_path):
    """A waypoint that rounds to 0.00 m above home is written 0.01 m; a start below the
    firmware's least takeoff height is refused (exit 2, one line)."""
    s = parse_scenario(scene(origin=ORIGIN, nfz=[]))
    path = np.array([[5, 5, 10], [50, 20, 0.004], [95, 90, 20]], float)
    mission = build_mission(path, s, ExportSettings(tolerance=0.001))
    altitudes = [item.z for item in mission.items if item.command == WAYPOINT]
    assert altitudes[0] == 0.01 and 0.0 not in altitudes
    for firmware, z in (("ardupilot", 0.5), ("px4", 2.0)):
        data = scene(origin=ORIGIN, start=[5, 5, z])
        scenario = tmp_path / "low.json"
        scenario.write_text(json.dumps(data))
        out = tmp_path / "low.plan"
        result = CliRunner().invoke(main, ["plan", str(scenario), "-o", str(out),
                                           "--firmware", firmware])
        assert result.exit_code == 2, result.output
        assert f"start: z = {z:g} m, but" in result.stderr and "raise the start" in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1 and not out.exists()
