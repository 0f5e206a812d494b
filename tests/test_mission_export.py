"""Path to mission: reduction, item layout, and the flown-leg guarantee."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import scene
from independent import file_legs, point_segment_distance
from pymavlink.dialects.v20 import common as mavlink
from scenes import random_scene

from uavplan import parse_scenario, plan
from uavplan.cli import main
from uavplan.core.errors import InputError, UnsafeMissionError
from uavplan.mission.build import build_mission
from uavplan.mission.export import export_mission
from uavplan.mission.fence import cylinder_entered
from uavplan.mission.formats import write_mission
from uavplan.mission.item import MissionItem, deg_to_e7
from uavplan.mission.safety import HARMLESS_COMMANDS, assess, ensure_safe, flown_route
from uavplan.mission.settings import ExportSettings
from uavplan.planning.flyable import BlockedColumnError
from uavplan.world.geodesy import local2geodetic

ROOT = Path(__file__).resolve().parent.parent
UNSEEN_SEEDS = range(100, 108)


@pytest.mark.parametrize("seed", UNSEEN_SEEDS)
@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_unseen_scenes_fly_legs_that_clear_every_nfz(tmp_path, seed, suffix):
    """400 m x 400 m x 80 m, 45 NFZ never seen: judged from the written file alone."""
    data = random_scene(seed)
    s = parse_scenario(data)
    result = plan(s, particles=40, iterations=60)
    assert result.feasible
    tolerance = 1.0
    exported = export_mission(result.path, s, ExportSettings(tolerance=tolerance, end="land"))
    path = tmp_path / f"m{suffix}"
    write_mission(path, exported.mission, s)

    legs = file_legs(path, suffix, data["origin"])
    centers = np.array([z["center"] for z in data["nfz"]])
    radii = np.array([z["radius"] for z in data["nfz"]])
    worst = min(point_segment_distance(c, a, b) - r
                for a, b in zip(legs[:-1], legs[1:], strict=True)
                for c, r in zip(centers, radii, strict=True))
    assert worst >= data["clearance"]
    airborne = legs[1:-1]  # all but the ground points at home and after landing
    assert np.all(airborne >= -0.01) and np.all(airborne <= np.array([400, 400, 80]) + 0.01)
    # every sample of the smoothed path lies within the tolerance of the flown legs
    cruise = legs[1:-2]  # takeoff point (the start) .. goal
    far = max(min(point_segment_distance(p, a, b) for a, b in zip(cruise[:-1], cruise[1:],
                                                                  strict=True))
              for p in result.path[::7])
    assert far <= tolerance + 0.01
    assert np.linalg.norm(cruise[0] - s.start) < 0.01 and np.linalg.norm(cruise[-1] - s.goal) < 0.01


@pytest.fixture(scope="module")
def irchel():
    s = parse_scenario(json.loads((ROOT / "missions" / "irchel-park.json").read_text()))
    return s, plan(s, algorithm="npso", particles=40, iterations=60)  # a swarm path


def test_items_are_takeoff_speed_waypoints_end(irchel):
    s, result = irchel
    settings = ExportSettings(end="rtl", speed=7.5, acceptance_radius=1.5)
    mission = build_mission(result.path, s, settings)
    commands = [item.command for item in mission.items]
    assert commands[:2] == [mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_DO_CHANGE_SPEED]
    assert commands[-1] == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert set(commands[2:-1]) == {mavlink.MAV_CMD_NAV_WAYPOINT}
    assert [item.seq for item in mission.items] == list(range(len(commands)))
    assert [item.current for item in mission.items] == [1] + [0] * (len(commands) - 1)
    speed = mission.items[1]
    assert (speed.param1, speed.param2, speed.param3) == (1.0, 7.5, -1.0)
    waypoints = mission.items[2:-1]
    assert all(w.param2 == 1.5 and w.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
               for w in waypoints)
    home = local2geodetic([s.start[0], s.start[1], 0.0], s.origin)[0]
    assert (deg_to_e7(mission.home.lat), deg_to_e7(mission.home.lon)) == (
        deg_to_e7(home[0]), deg_to_e7(home[1]))
    takeoff = mission.items[0]
    assert abs(takeoff.z - s.start[2]) < 0.01  # relative altitude = local z at these ranges
    goal = local2geodetic(s.goal, s.origin)[0]
    assert (waypoints[-1].x, waypoints[-1].y) == (deg_to_e7(goal[0]), deg_to_e7(goal[1]))
    # relative altitude is the height above home, local z at any range (1 cm steps)
    assert abs(waypoints[-1].z - s.goal[2]) <= 0.005


@pytest.mark.parametrize(("end", "command", "z"), [
    ("land", mavlink.MAV_CMD_NAV_LAND, 0.0),
    ("loiter", mavlink.MAV_CMD_NAV_LOITER_UNLIM, None),
])
def test_end_actions_sit_at_the_goal(irchel, end, command, z):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings(end=end))
    last, goal = mission.items[-1], mission.items[-2]
    assert last.command == command and (last.x, last.y) == (goal.x, goal.y)
    assert last.z == (goal.z if z is None else z)


def test_no_end_action_and_px4_yaw(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings(end="none", firmware="px4"))
    assert mission.items[-1].command == mavlink.MAV_CMD_NAV_WAYPOINT
    assert all(np.isnan(item.param4) for item in mission.items)
    assert mission.firmware == "px4"


def test_looser_tolerance_needs_fewer_items_and_the_limit_is_enforced(irchel):
    s, result = irchel
    counts = [len(build_mission(result.path, s, ExportSettings(tolerance=t)).items)
              for t in (0.05, 0.3, 1.0, 5.0)]
    assert counts == sorted(counts, reverse=True) and counts[0] > counts[-1]
    with pytest.raises(InputError, match="--max-items 4") as caught:
        build_mission(result.path, s, ExportSettings(tolerance=0.05, max_items=4))
    assert caught.value.exit_code == 2


def test_every_leg_of_a_built_mission_is_checked_from_the_items(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings(end="land"))
    report = ensure_safe(mission, s)
    labels = report.route.labels
    assert labels[:3] == ["home", "seq 0 (climb)", "seq 0"]
    assert labels[-2:] == [f"seq {len(mission.items) - 1} (approach)",
                           f"seq {len(mission.items) - 1}"]
    assert np.linalg.norm(report.route.points[0] - [s.start[0], s.start[1], 0]) < 0.01
    assert np.linalg.norm(report.route.points[2] - s.start) < 0.01
    assert report.min_clearance >= s.clearance


def _move(mission, seq, point, scenario):
    lat, lon, alt = local2geodetic(point, scenario.origin)[0]
    items = list(mission.items)
    items[seq] = replace(items[seq], x=deg_to_e7(lat), y=deg_to_e7(lon),
                         z=alt - mission.home.alt)
    return replace(mission, items=items)


def test_a_waypoint_moved_into_a_zone_is_caught_naming_legs_and_zone(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings())
    bad = _move(mission, 3, s.nfz_centers[4], s)
    report = assess(bad, s)
    assert not report.safe
    hits = {(v.leg, v.nfz) for v in report.violations}
    assert ("seq 2 -> seq 3", 4) in hits and ("seq 3 -> seq 4", 4) in hits
    assert min(v.clearance for v in report.violations) == pytest.approx(-s.nfz_radii[4], abs=0.01)
    with pytest.raises(UnsafeMissionError, match=r"leg seq \d -> seq \d: clearance -?\d+\.\d+ m"
                                                 r" to nfz\[\d\], 2 m required") as caught:
        ensure_safe(bad, s)
    assert caught.value.exit_code == 4


def test_a_leg_grazing_a_zone_by_less_than_the_clearance_is_caught(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings(end="none"))
    zone = 1
    # put the goal waypoint 1 m off the zone's surface (clearance is 2 m)
    direction = s.goal - s.nfz_centers[zone]
    near = s.nfz_centers[zone] + direction / np.linalg.norm(direction) * (s.nfz_radii[zone] + 1)
    report = assess(_move(mission, len(mission.items) - 1, near, s), s)
    grazing = [v for v in report.violations if v.nfz == zone]
    assert grazing and min(v.clearance for v in grazing) == pytest.approx(1.0, abs=0.02)


def test_bounds_are_checked(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings())
    high = _move(mission, 2, [s.goal[0], s.goal[1], s.bounds_max[2] + 5], s)
    messages = [v.message for v in assess(high, s).violations if v.nfz is None]
    assert messages and "outside the bounds" in messages[0]


def test_absolute_frames_and_another_home_altitude_fly_the_same_legs(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings())
    reference = flown_route(mission, s).points
    absolute = replace(mission, items=[
        replace(i, frame=mavlink.MAV_FRAME_GLOBAL_INT, z=i.z + mission.home.alt)
        if i.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT else i for i in mission.items])
    assert np.abs(flown_route(absolute, s).points - reference).max() < 1e-6
    # a home 5 m higher with every relative altitude 5 m lower is the same flight,
    # except the ground point at home itself
    raised = replace(mission, home=replace(mission.home, alt=mission.home.alt + 5), items=[
        replace(i, z=i.z - 5) if i.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT else i
        for i in mission.items])
    assert np.abs(flown_route(raised, s).points[1:] - reference[1:]).max() < 1e-6


@pytest.mark.parametrize(("command", "param3", "frame", "fragment"), [
    (mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT, 0.0, 6, "does not fly a straight leg"),
    (mavlink.MAV_CMD_NAV_LOITER_TURNS, 20.0, 6, "does not fly a straight leg"),
    (mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, "frame 11"),
    (mavlink.MAV_CMD_DO_JUMP, 0.0, 2, "DO_JUMP"),
])
def test_legs_that_cannot_be_verified_make_a_mission_unsafe(irchel, command, param3, frame,
                                                            fragment):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings())
    items = list(mission.items)
    items[2] = replace(items[2], command=command, param3=param3, frame=frame)
    report = assess(replace(mission, items=items), s)
    assert not report.safe and fragment in report.problems()[0]
    with pytest.raises(UnsafeMissionError):
        ensure_safe(replace(mission, items=items), s)


def test_return_to_launch_is_reported_as_not_checked_with_the_zones_under_its_line(irchel):
    s, result = irchel
    report = ensure_safe(build_mission(result.path, s, ExportSettings(end="rtl")), s)
    (note,) = report.notes
    assert report.safe and "return to launch" in note and "not checked" in note
    # independently: the footprints (radius + clearance) the goal -> home line crosses
    home, goal = np.array([s.start[0], s.start[1], 0.0]), s.goal * [1, 1, 0]
    crossed = [i for i, (c, r) in enumerate(zip(s.nfz_centers, s.nfz_radii, strict=True))
               if point_segment_distance(c * [1, 1, 0], goal, home) < r + s.clearance]
    assert crossed, "irchel-park's zones sit on the diagonal"
    assert ", ".join(f"nfz[{i}]" for i in crossed) in note
    top = max(s.nfz_centers[i, 2] + s.nfz_radii[i] + s.clearance for i in crossed)
    assert f"return above {top:.1f} m" in note
    landing = build_mission(result.path, s, ExportSettings(end="land"))
    assert assess(landing, s).notes == []


def test_a_climb_through_a_zone_under_the_start_is_refused():
    s = parse_scenario(scene(start=[10, 10, 30], nfz=[{"center": [10, 10, 12], "radius": 5}]))
    with pytest.raises(BlockedColumnError, match=r"nfz\[0\] blocks the climb from the ground to"
                                                 r" the start at \(10\.0, 10\.0\)") as caught:
        plan(s)
    assert caught.value.exit_code == 2
    # planned anyway, the exporter's own flown-leg check still refuses the mission
    result = plan(s, climb=False)
    assert result.feasible
    with pytest.raises(UnsafeMissionError, match=r"leg home -> seq 0 \(climb\).*nfz\[0\]"):
        export_mission(result.path, s, ExportSettings())


def _must_not_run(*args, **kwargs):
    raise AssertionError("the swarm ran for a scenario whose mission cannot be flown")


@pytest.mark.parametrize(("start", "goal", "zone", "blocked"), [
    ([10, 10, 30], [95, 90, 20], {"center": [10, 10, 12], "radius": 5},
     "the climb from the ground to the start"),
    ([5, 5, 10], [90, 90, 30], {"center": [90, 90, 12], "radius": 5},
     "the landing descent at the goal"),
    # 1.01 m from the descent, clearance 1 m: inside the 2 cm the exporter keeps for rounding
    ([5, 5, 10], [90, 90, 30], {"center": [96.01, 90, 12], "radius": 5},
     "the landing descent at the goal"),
])
def test_zones_on_the_climb_or_descent_are_refused_before_planning(start, goal, zone, blocked,
                                                                   monkeypatch, write_scene,
                                                                   tmp_path):
    monkeypatch.chdir(tmp_path)
    data = scene(start=start, goal=goal, nfz=[zone])
    s = parse_scenario(data)
    monkeypatch.setattr("uavplan.planning.swarm.optimise", _must_not_run)
    with pytest.raises(BlockedColumnError, match=re.escape(f"nfz[0] blocks {blocked}")) as caught:
        plan(s)
    assert caught.value.exit_code == 2
    run = CliRunner().invoke(main, ["plan", str(write_scene(data)), "-q", "-o", "m.plan"])
    assert run.exit_code == 2 and f"nfz[0] blocks {blocked}" in run.stderr
    assert not Path("m.plan").exists()


def test_a_zone_over_the_goal_is_no_obstacle_without_a_landing():
    s = parse_scenario(scene(start=[5, 5, 10], goal=[90, 90, 30],
                             nfz=[{"center": [90, 90, 12], "radius": 5}]))
    result = plan(s, landing=False)
    assert result.feasible
    export_mission(result.path, s, ExportSettings(end="loiter"))
    with pytest.raises(UnsafeMissionError, match=r"\(approach\) -> seq \d+: clearance"):
        export_mission(result.path, s, ExportSettings(end="land"))


def test_a_zone_above_the_start_does_not_block():
    s = parse_scenario(scene(start=[10, 10, 10], nfz=[{"center": [10, 10, 30], "radius": 5}]))
    assert plan(s).feasible


def test_a_zone_just_clear_of_the_climb_is_accepted():
    # 1.03 m from the column with clearance 1: clear by more than 1 m + 2 cm
    s = parse_scenario(scene(start=[10, 10, 30], nfz=[{"center": [16.03, 10, 12], "radius": 5}]))
    result = plan(s)
    assert result.feasible
    export_mission(result.path, s, ExportSettings())


def test_geofence_leaves_out_zones_the_route_flies_over(irchel):
    s0, result = irchel
    # a zone right under the first cruise leg, well below it
    leg_mid = (result.path[0] + result.path[40]) / 2
    under = {"center": [leg_mid[0], leg_mid[1], 0.0], "radius": 3.0}
    s = parse_scenario({**s0.to_dict(), "nfz": [*s0.to_dict()["nfz"], under]})
    exported = export_mission(result.path, s, ExportSettings(), geofence=True)
    entered = cylinder_entered(exported.report.route, s, 1.5)  # ArduPilot's track margin
    assert entered[-1] and exported.fence_skipped == list(np.nonzero(entered)[0])
    assert len(exported.mission.fence) == s.nfz_count - len(exported.fence_skipped)
    kept = [i for i in range(s.nfz_count) if i not in exported.fence_skipped]
    for item, zone in zip(exported.mission.fence, kept, strict=True):
        assert item.command == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
        assert item.mission_type == mavlink.MAV_MISSION_TYPE_FENCE
        assert item.param1 == s.nfz_radii[zone]
        # independently: no route point or leg comes within the radius horizontally
        c = s.nfz_centers[zone] * [1, 1, 0]
        flat = exported.report.route.points * [1, 1, 0]
        gap = min(point_segment_distance(c, a, b) for a, b in zip(flat[:-1], flat[1:],
                                                                  strict=True))
        assert gap >= s.nfz_radii[zone]
    assert any("not exported" in w and f"nfz[{s.nfz_count - 1}]" in w
               for w in exported.warnings())


def test_a_takeoff_away_from_the_climb_cannot_be_verified(irchel):
    s, result = irchel
    mission = build_mission(result.path, s, ExportSettings())
    moved = _move(mission, 0, s.start + [3.0, 0.0, 0.0], s)
    report = assess(moved, s)
    assert not report.safe
    assert report.problems()[0].startswith("seq 0: takeoff position is 3.0 m from where")


def _with_item(mission, at, command, **fields):
    """``mission`` with one more item before index ``at``, seqs renumbered."""
    item = MissionItem(seq=0, frame=mavlink.MAV_FRAME_MISSION, command=command, **fields)
    items = [*mission.items[:at], item, *mission.items[at:]]
    return replace(mission, items=[replace(i, seq=k) for k, i in enumerate(items)])


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_check_refuses_a_mission_that_moves_home_under_its_altitudes(tmp_path, suffix,
                                                                     write_scene):
    """Climb to 70 m, set home 40 m lower, fly on at 'relative 60 m' across a zone that
    reaches 28 m: judged from the first home the legs clear it; flown, they cut through."""
    data = scene(start=[5, 5, 70], goal=[95, 90, 60], bounds={"min": [0, 0, 0],
                                                              "max": [100, 100, 80]},
                 nfz=[{"center": [50, 47, 20], "radius": 8}])
    s = parse_scenario(data)
    path = np.linspace(s.start, s.goal, 50)
    mission = build_mission(path, s, ExportSettings(end="none"))
    lat, lon, _ = local2geodetic(s.start, s.origin)[0]
    moved = _with_item(mission, 1, mavlink.MAV_CMD_DO_SET_HOME, param1=0.0, x=deg_to_e7(lat),
                       y=deg_to_e7(lon), z=mission.home.alt - 40.0)
    moved = replace(moved, items=[replace(i, frame=mavlink.MAV_FRAME_GLOBAL) if
                                  i.command == mavlink.MAV_CMD_DO_SET_HOME else i
                                  for i in moved.items])
    assert ensure_safe(mission, s).safe  # without the DO_SET_HOME: clear by > 30 m
    out = tmp_path / f"moved{suffix}"
    write_mission(out, moved, s)
    result = CliRunner().invoke(main, ["check", str(out), str(write_scene(data))])
    assert result.exit_code == 4, result.output
    assert ("UNSAFE seq 1: DO_SET_HOME (179) moves the home that relative altitudes are"
            " measured from") in result.stdout


@pytest.mark.parametrize(("command", "fragment"), [
    (mavlink.MAV_CMD_DO_JUMP, "DO_JUMP (177) repeats legs"),
    (mavlink.MAV_CMD_DO_CHANGE_ALTITUDE, "DO_CHANGE_ALTITUDE (186) changes the altitude"),
    (mavlink.MAV_CMD_CONDITION_CHANGE_ALT, "CONDITION_CHANGE_ALT (113) changes the altitude"),
    (mavlink.MAV_CMD_DO_REPOSITION, "DO_REPOSITION (192) sends the vehicle"),
    (mavlink.MAV_CMD_DO_LAND_START, "DO_LAND_START (189)"),
    (mavlink.MAV_CMD_DO_GO_AROUND, "DO_GO_AROUND (191)"),
    (mavlink.MAV_CMD_DO_SET_MODE, "DO_SET_MODE (176)"),
    (mavlink.MAV_CMD_DO_FENCE_ENABLE, "DO_FENCE_ENABLE (207) is not known to leave"),
    (31000, "WAYPOINT_USER_1 (31000) is not known"),
    (40000, "command 40000 is not known"),
])
def test_commands_off_the_allow_list_cannot_be_verified(irchel, command, fragment):
    s, result = irchel
    moved = _with_item(build_mission(result.path, s, ExportSettings()), 2, command)
    report = assess(moved, s)
    assert not report.safe
    assert report.problems() == [f"seq 2: {fragment}" + report.problems()[0].split(fragment)[1]]
    assert report.problems()[0].endswith("it cannot be verified")


@pytest.mark.parametrize("command", sorted(HARMLESS_COMMANDS))
def test_harmless_commands_are_allowed(irchel, command):
    s, result = irchel
    assert assess(_with_item(build_mission(result.path, s, ExportSettings()), 2, command), s).safe


@pytest.mark.parametrize("offset", [40_000.0, 100_000.0, 199_800.0])
def test_a_start_far_from_the_origin_exports_and_checks(tmp_path, offset, write_scene):
    """No zones, 40 km / 100 km / 199.8 km east (the bounds may reach 200 km): the takeoff
    climbs where the check expects it."""
    data = scene(bounds={"min": [offset, 0, 0], "max": [offset + 100, 100, 150]},
                 start=[offset + 5, 5, 140], goal=[offset + 95, 90, 120], nfz=[])
    s = parse_scenario(data)
    result = plan(s, particles=10, iterations=5)
    assert result.feasible
    exported = export_mission(result.path, s, ExportSettings())
    route = exported.report.route.points
    assert np.linalg.norm(route[1, :2] - route[2, :2]) < 0.02  # climb top is the takeoff
    assert np.linalg.norm(route[2] - s.start) < 0.02
    assert np.linalg.norm(route[0] - [*s.start[:2], 0.0]) < 0.02  # home under the start
    out = tmp_path / "far.plan"
    write_mission(out, exported.mission, s)
    check = CliRunner().invoke(main, ["check", str(out), str(write_scene(data))])
    assert check.exit_code == 0, check.output
    legs = file_legs(out, ".plan", data["origin"])
    assert np.linalg.norm(legs[2] - s.start) < 0.02 and np.linalg.norm(legs[-2] - s.goal) < 0.02


@pytest.mark.parametrize("offset", [0.0, 40_000.0])
def test_a_fence_column_is_the_local_vertical_far_out(offset):
    """The autopilot's fence column is the geodetic vertical over the footprint, the
    local vertical at any distance (uavplan.world.geodesy): a leg 0.3 m beside the
    footprint 60 m above its ceiling stays out of the column 40 km out as at the origin,
    and one 0.005 m beside it (within the 1e-7 degree rounding) is taken as entering it."""
    from uavplan.mission.safety import FlownRoute

    base = np.array([offset, 0.0, 0.0])
    s = parse_scenario(scene(bounds={"min": (base - [0, 50, 0]).tolist(),
                                     "max": (base + [100, 50, 100]).tolist()},
                             start=(base + [1, -40, 80]).tolist(),
                             goal=(base + [99, -40, 80]).tolist(),
                             nfz=[{"shape": "cylinder", "center": (base[:2] + [50, 0]).tolist(),
                                   "radius": 5.0, "ceiling": 20.0}]))
    for beside, entered in ((5.3, False), (5.005, True)):
        leg = np.array([base + [0, beside, 80], base + [100, beside, 80]])
        route = FlownRoute(leg, ["home", "seq 1"], np.array([True]))
        assert cylinder_entered(route, s)[0] == entered
    # what the autopilot enforces: a fixed latitude and longitude, local (x, y) at any z
    from uavplan.world.geodesy import geodetic2local, local2geodetic

    column = local2geodetic([base + [50, 5.3, 0], base + [50, 5.3, 80]], s.origin)
    assert np.allclose(column[0, :2], column[1, :2], rtol=0, atol=1e-12)
    assert np.abs(geodetic2local(column, s.origin)[:, :2] - (base[:2] + [50, 5.3])).max() < 1e-6
