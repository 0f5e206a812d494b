"""``check-flight`` on the published real logs in ``../shared/real/flightlogs`` (SOURCES.md).

Each test reads the track again without uavplan (pymavlink's
``mavutil.mavlink_connection`` for tlogs, pyulog for ULogs; ENU by
``tests/independent.py``), places zones on and off it, and holds the report to
that reading. With CI=true a missing ``../shared`` log fails instead of skipping.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import require_shared
from independent import enu, point_segment_distance

from uavplan.cli import main
from uavplan.flight.logs import read_flights

LOGS = Path(__file__).resolve().parents[1].parent / "shared" / "real" / "flightlogs"


def real(name: str) -> Path:
    path = LOGS / name
    require_shared(path)
    return path


def run(*args):
    return CliRunner().invoke(main, ["check-flight", *map(str, args)])


def tlog_positions(path: Path) -> np.ndarray:
    """(N, 5) time s, lat, lon, alt m, relative alt m of every GLOBAL_POSITION_INT, file order."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(path))
    rows = []
    while (msg := log.recv_match(type="GLOBAL_POSITION_INT")) is not None:
        rows.append((msg.time_boot_ms / 1e3, msg.lat * 1e-7, msg.lon * 1e-7, msg.alt / 1e3,
                     msg.relative_alt / 1e3))
    log.close()
    return np.array(rows)


def ulog_topic(path: Path, name: str):
    from pyulog import ULog

    log = ULog(str(path))
    return [d for d in log.data_list if d.name == name]


def scene_file(tmp_path: Path, origin, points: np.ndarray, nfz: list[dict]) -> Path:
    """A scenario at ``origin`` (lat, lon, alt) whose bounds hold the local ``points``."""
    low = np.floor(points.min(axis=0)) - [200, 200, 20]
    high = np.ceil(points.max(axis=0)) + [200, 200, 100]
    low[2] = min(low[2], -5.0)
    path = tmp_path / "real.json"
    path.write_text(json.dumps({
        "name": "real", "origin": dict(zip(("lat", "lon", "alt"), map(float, origin),
                                            strict=True)),
        "bounds": {"min": low.tolist(), "max": high.tolist()},
        "start": (low + 1).tolist(), "goal": (low + 2).tolist(), "nfz": nfz, "clearance": 1.0}))
    return path


def local(rows: np.ndarray, origin) -> np.ndarray:
    return np.array([enu(lat, lon, alt, *origin) for lat, lon, alt in rows])


def min_distance(center: np.ndarray, points: np.ndarray) -> float:
    return min(point_segment_distance(center, a, b) for a, b in zip(points[:-1], points[1:],
                                                                   strict=True))


def on_and_off(tmp_path, log: Path, origin, points: np.ndarray, times: np.ndarray,
               radius: float, above: float):
    """A sphere at the track's highest sample (entered) and one ``above`` m over it (kept)."""
    top = int(np.argmax(points[:, 2]))
    on = scene_file(tmp_path, origin, points, [{"center": points[top].tolist(),
                                               "radius": radius}])
    result = run(log, on)
    assert result.exit_code == 4, result.output
    assert "track enters nfz[0]" in result.stderr
    entered = float(result.stderr.split("enters nfz[0] at t=")[1].split(" s")[0])
    assert times[top - 50] <= entered <= times[top] + 0.05
    center = points[top] + [0.0, 0.0, above]
    off = scene_file(tmp_path, origin, points, [{"center": center.tolist(),
                                                "radius": radius}])
    result = run(log, off)
    assert result.exit_code == 0, result.output
    reported = float(result.stdout.split("nfz[0]: min clearance ")[1].split(" m")[0])
    assert reported == pytest.approx(min_distance(center, points) - radius, abs=0.05)
    return result


def test_vtol_tlog_one_flight_late_packets_in_order(tmp_path):
    """ArduPlane VTOL SITL: three packets 1.2 s late are not a reboot; up to 63 m above home
    (56.6 m above where the log starts: home was set lower, before the log)."""
    log = real("UAVLogViewer_vtol.tlog")
    theirs = tlog_positions(log)
    back = np.flatnonzero(np.diff(theirs[:, 0]) < 0)
    assert len(back) == 1 and -1.3 < np.diff(theirs[:, 0])[back[0]] < -1.1
    theirs = theirs[np.argsort(theirs[:, 0], kind="stable")]
    (ours,) = read_flights(log)
    assert len(ours) == len(theirs) == 807
    np.testing.assert_array_equal(ours.time, theirs[:, 0])
    np.testing.assert_allclose(np.column_stack([ours.lat, ours.lon, ours.alt]), theirs[:, 1:4])
    assert any("3 GLOBAL_POSITION_INT samples arrived late" in n for n in ours.notes)
    origin = theirs[0, 1:4]
    points = local(theirs[:, 1:4], origin)
    assert 56.0 < points[:, 2].max() < 57.0 and 62.0 < theirs[:, 4].max() < 64.0
    result = on_and_off(tmp_path, log, origin, points, theirs[:, 0], 5.0, 30.0)
    assert "(fused position)" in result.stdout and "bounds: inside throughout" in result.stdout


def test_junk_prefixed_tlog_reboot_glitch_and_ground(tmp_path):
    """MAVLink 2 with a junk prefix: every GLOBAL_POSITION_INT pymavlink reads, a reboot
    before the fix, a 3-sample 1,584 m relative-altitude glitch, and a vehicle that never
    leaves the ground: inside a ground-floored cylinder around it, not in one beside it."""
    log = real("UAVLogViewer_flight_logs.tlog")
    theirs = tlog_positions(log)
    assert len(theirs) == 3067
    fall = int(np.flatnonzero(np.diff(theirs[:, 0]) < -5.0)[0]) + 1  # the clock restarts
    assert (theirs[:fall, 1:3] == 0).all()  # no fix before the reboot
    after = theirs[fall:]
    after = after[(after[:, 1] != 0) | (after[:, 2] != 0)]
    (ours,) = read_flights(log)
    assert (ours.flight, ours.flights) == (2, 2)
    np.testing.assert_array_equal(ours.time, after[:, 0])
    assert any("junk" in n for n in ours.notes)
    glitch = after[after[:, 4] > 1000.0]
    assert len(glitch) == 3
    origin = (*after[-1, 1:3], after[-1, 3])  # the ground where it ends
    points = local(after[:, 1:4], origin)
    ground = points[-1]
    inside = [{"shape": "cylinder", "center": ground[:2].tolist(), "radius": 10.0,
               "floor": 0.0, "ceiling": 50.0}]
    result = run(log, scene_file(tmp_path, origin, points[-100:], inside))
    assert result.exit_code == 0, result.output
    assert f"glitch at t={glitch[0, 0]:.1f} s: 3 samples, relative altitude 1584 m" \
        in result.stdout
    assert "nothing was flown" in result.stdout and "UNSAFE" not in result.stdout
    assert "on the ground inside nfz[0]'s footprint" in result.stdout
    reach = float(np.hypot(*(points[:, :2] - ground[:2]).T).max())  # it taxied this far
    beside = [dict(inside[0], center=(ground[:2] + [reach + 20.0, 0.0]).tolist())]
    result = run(log, scene_file(tmp_path, origin, points[-100:], beside))
    assert result.exit_code == 0 and "on the ground inside" not in result.stdout


def test_px4_sitl_ulog_hop(tmp_path):
    """PX4 SITL with vehicle_global_position: a ~2 m hop, judged, on and off."""
    log = real("pyulog_sample_px4_events.ulg")
    (topic,) = ulog_topic(log, "vehicle_global_position")
    data = topic.data
    (ours,) = read_flights(log)
    np.testing.assert_allclose(ours.lat, data["lat"])
    np.testing.assert_allclose(ours.alt, data["alt"])
    rows = np.column_stack([data["lat"], data["lon"], data["alt"]])
    origin = rows[0]
    points = local(rows, origin)
    assert 1.5 < points[:, 2].max() - points[0, 2] < 3.0
    on_and_off(tmp_path, log, origin, points, data["timestamp"] / 1e6, 0.3, 5.0)


@pytest.mark.parametrize("name", ["pyulog_sample_log_small.ulg",
                                  "pyulog_sample_logging_tagged_and_default_params.ulg"])
def test_ulogs_with_only_gps_use_the_3d_fixes(tmp_path, name):
    log = real(name)
    (gps,) = ulog_topic(log, "vehicle_gps_position")
    fixed = gps.data["fix_type"] >= 3
    (ours,) = read_flights(log)
    assert ours.message == "vehicle_gps_position" and len(ours) == int(fixed.sum())
    np.testing.assert_allclose(ours.lat, gps.data["lat"][fixed] * 1e-7)
    rows = np.column_stack([gps.data["lat"][fixed] * 1e-7, gps.data["lon"][fixed] * 1e-7,
                            gps.data["alt"][fixed] / 1e3])
    points = local(rows, rows[0])
    inside = [{"shape": "cylinder", "center": points[0, :2].tolist(), "radius": 5.0,
               "floor": 0.0, "ceiling": 30.0}]
    result = run(log, scene_file(tmp_path, rows[0], points, inside))
    assert result.exit_code == 0, result.output
    assert "(GPS)" in result.stdout and "nothing was flown" in result.stdout
    assert "on the ground inside nfz[0]'s footprint" in result.stdout
    unfixed = int((~fixed).sum())
    assert (f"{unfixed} vehicle_gps_position samples without a 3D fix" in result.stdout) \
        == (unfixed > 0)


@pytest.mark.parametrize("name", ["pyulog_sample.ulg", "pyulog_sample_appended_multiple.ulg"])
def test_ulogs_without_positions_are_refused_saying_so(tmp_path, name):
    log = real(name)
    for topic in ("vehicle_global_position", "vehicle_gps_position", "sensor_gps"):
        assert not ulog_topic(log, topic)
    path = scene_file(tmp_path, (47.0, 8.0, 400.0), np.zeros((1, 3)), [])
    result = run(log, path)
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line == (f"uavplan: error: {log}: no vehicle_global_position / vehicle_gps_position"
                    " / sensor_gps messages: the PX4 ULog holds no positions")
