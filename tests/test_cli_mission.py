"""`uavplan plan -o MISSION` and `uavplan check` as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from click.testing import CliRunner
from conftest import scene
from pymavlink.dialects.v20 import common as mavlink

from uavplan.cli import main
from uavplan.world.geodesy import local2geodetic
from uavplan.world.scenario import load_scenario

ZONES = [{"center": [50, 50, 15], "radius": 12}, {"center": [30, 70, 20], "radius": 8}]
# the vertical climb from home to the start passes through this zone
UNDER_START = scene(start=[10, 10, 30], nfz=[{"center": [10, 10, 12], "radius": 5}])


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _one_line_error(result, code, fragment):
    assert result.exit_code == code, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uavplan: error: "), result.stderr
    assert fragment in lines[0]
    assert "Traceback" not in result.output


@pytest.mark.parametrize("suffix", [".plan", ".waypoints", ".geojson"])
def test_plan_writes_a_mission_and_says_how_many_items(write_scene, tmp_path, suffix):
    out = tmp_path / f"m{suffix}"
    result = _run("plan", write_scene(scene(nfz=ZONES)), "-o", out, "--speed", "4",
                  "--end", "land", "--tolerance", "0.5", "--acceptance-radius", "0.8")
    assert result.exit_code == 0, result.output
    wrote = result.stderr.strip().splitlines()[-1]
    assert wrote.startswith(f"wrote {out}: ") and "mission items" in wrote
    count = int(wrote.split(": ")[1].split()[0])
    text = out.read_text()
    if suffix == ".plan":
        items = json.loads(text)["mission"]["items"]
        assert len(items) == count
        assert [i["command"] for i in items][:2] == [mavlink.MAV_CMD_NAV_TAKEOFF,
                                                    mavlink.MAV_CMD_DO_CHANGE_SPEED]
        assert items[-1]["command"] == mavlink.MAV_CMD_NAV_LAND
        assert {i["params"][1] for i in items if i["command"] == 16} == {0.8}
    elif suffix == ".waypoints":
        assert len(text.splitlines()) == count + 2  # header and home
    else:
        assert json.loads(text)["type"] == "FeatureCollection"


# a low wall across the box (tops at 12 m, ceiling 40 m): every path flies over it
LOW_WALL = [{"center": [x, 50, 0], "radius": 12} for x in range(0, 101, 20)]


def test_plan_geofence_and_firmware_reach_the_plan(write_scene, tmp_path):
    out = tmp_path / "m.plan"
    zones = [*LOW_WALL, ZONES[1]]
    result = _run("plan", write_scene(scene(nfz=zones)), "-o", out, "--geofence",
                  "--firmware", "px4")
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["mission"]["firmwareType"] == mavlink.MAV_AUTOPILOT_PX4
    circles = doc["geoFence"]["circles"]
    assert all(c["inclusion"] is False for c in circles)
    # the path flies over the wall's zones: left out, with a warning
    skipped = [i for i in range(len(zones)) if f"nfz[{i}]" in result.stderr]
    assert "not exported" in result.stderr and skipped
    assert set(skipped) >= {2, 3}  # the wall's middle, under the straight line
    kept = [z["radius"] for i, z in enumerate(zones) if i not in skipped]
    assert sorted(c["circle"]["radius"] for c in circles) == sorted(kept)
    assert f"and {len(kept)} fence items" in result.stderr


@pytest.mark.parametrize(("args", "fragment"), [
    (["--geofence", "-o", "{dir}/m.waypoints"], "--geofence needs a .plan output"),
    (["--max-items", "3", "--tolerance", "0.01", "-o", "{dir}/m.plan"], "--max-items 3"),
    (["-o", "{dir}/m.kml"], "unknown output format '.kml'"),
])
def test_bad_mission_options_exit_2_and_write_nothing(write_scene, tmp_path, args, fragment):
    args = [a.format(dir=tmp_path) for a in args]
    result = _run("plan", write_scene(scene(nfz=ZONES)), "-q", *args)
    _one_line_error(result, 2, fragment)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]


def test_bad_option_values_are_refused_by_the_option_parser(write_scene, tmp_path):
    result = _run("plan", write_scene(scene()), "--speed", "0", "-o", tmp_path / "m.plan")
    assert result.exit_code == 2 and not (tmp_path / "m.plan").exists()


def test_unflyable_mission_exits_2_and_leaves_an_existing_file_alone(write_scene, tmp_path):
    # the climb is judged before planning (a path cannot fix it), so this is bad input
    out = tmp_path / "m.plan"
    out.write_text("old contents\n")
    result = _run("plan", write_scene(UNDER_START), "-q", "-o", out)
    _one_line_error(result, 2, "nfz[0] blocks the climb from the ground to the start")
    assert out.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.plan", "scene.json"]


@pytest.fixture
def mission_files(write_scene, tmp_path):
    source = write_scene(scene(nfz=ZONES))
    files = {}
    for suffix in (".plan", ".waypoints"):
        files[suffix] = tmp_path / f"m{suffix}"
        assert _run("plan", source, "-q", "--end", "rtl", "-o", files[suffix]).exit_code == 0
    return source, files


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_check_passes_our_missions(mission_files, suffix):
    source, files = mission_files
    result = _run("check", files[suffix], source)
    assert result.exit_code == 0, result.output
    first = result.stdout.splitlines()[0]
    assert "items" in first and "min clearance" in first
    assert "2.5 m required (1 m clearance + 1.5 m track margin)" in first
    assert "return to launch" in result.stdout


def test_check_lists_every_offending_leg_and_exits_4(mission_files):
    source, files = mission_files
    doc = json.loads(files[".plan"].read_text())
    home = doc["mission"]["plannedHomePosition"]
    zone_centre_alt = 15.0
    # move the second waypoint onto nfz[0]'s centre
    lat, lon, alt = local2geodetic([50, 50, zone_centre_alt], load_scenario(source).origin)[0]
    doc["mission"]["items"][2]["params"][4:7] = [lat, lon, alt - home[2]]
    bad = files[".plan"].with_name("bad.plan")
    bad.write_text(json.dumps(doc))
    result = _run("check", bad, source)
    _one_line_error(result, 4, "2 unsafe or unverifiable leg(s)")
    unsafe = [line for line in result.stdout.splitlines() if line.startswith("UNSAFE")]
    assert len(unsafe) == 2
    assert "seq 1 -> seq 2" in unsafe[0] and "seq 2 -> seq 3" in unsafe[1]
    assert all("nfz[0]" in line for line in unsafe)


def test_check_refuses_a_foreign_spline_mission(tmp_path, write_scene):
    source = write_scene(scene(nfz=[]))
    foreign = tmp_path / "foreign.waypoints"
    foreign.write_text(
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t47.3977900\t8.5456600\t488.0\t1\n"
        "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10\t1\n"
        "2\t0\t3\t82\t0\t0\t0\t0\t47.3980000\t8.5460000\t10\t1\n"
    )
    result = _run("check", foreign, source)
    _one_line_error(result, 4, "seq 1: NAV_SPLINE_WAYPOINT (82) does not fly a straight leg")


@pytest.mark.parametrize(("name", "text", "fragment"), [
    ("bad.plan", '{"fileType": "Plan", "mission": {"items": [}}', "line 1"),
    ("bad.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\n", "line 2: expected 12"),
    ("missing.plan", None, "cannot read mission"),
])
def test_check_of_a_malformed_file_exits_2_in_a_real_process(tmp_path, write_scene, name, text,
                                                             fragment):
    source = write_scene(scene())
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "uavplan", "check", str(path), str(source)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and str(path) in lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout


@pytest.mark.parametrize(("firmware", "option", "margin"), [
    ("ardupilot", [], 1.5), ("px4", [], 2.0), ("px4", ["--track-margin", "0.5"], 0.5),
])
def test_mission_legs_keep_the_clearance_plus_the_track_margin(
        write_scene, tmp_path, firmware, option, margin):
    """The legs of a written mission clear every zone by clearance + track margin, judged
    by an independent segment check, and `check` holds the file to the same."""
    from independent import leg_clearance

    source = write_scene(scene(nfz=ZONES))
    out = tmp_path / "m.waypoints"
    result = _run("plan", source, "-o", out, "--firmware", firmware, *option)
    assert result.exit_code == 0, result.output
    assert f"(1 m clearance + {margin:g} m track margin)" in result.stderr
    gap = leg_clearance(out, json.loads(source.read_text()))
    assert gap >= 1.0 + margin
    tighter = _run("check", out, source, "--track-margin", f"{gap - 1.0 + 0.05:g}")
    assert tighter.exit_code == 4 and "UNSAFE" in tighter.stdout
    assert _run("check", out, source, *option).exit_code == 0


def test_only_what_is_flown_is_held_to_the_climb_and_the_landing(write_scene, tmp_path):
    """A zone over the goal blocks `--end land` but not `--end loiter`; a zone under the
    start blocks every mission but not a path .json, which flies neither."""
    over_goal = write_scene(scene(nfz=[{"center": [95, 90, 8], "radius": 5}]), "goal.json")
    _one_line_error(_run("plan", over_goal, "-q", "-o", tmp_path / "land.plan"), 2,
                    "nfz[0] blocks the")
    assert _run("plan", over_goal, "-q", "--end", "loiter",
                "-o", tmp_path / "loiter.plan").exit_code == 0
    under_start = write_scene(UNDER_START, "start.json")
    assert _run("plan", under_start, "-q", "-o", tmp_path / "path.json").exit_code == 0
