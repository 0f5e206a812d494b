"""``uavplan check-flight``: flight logs (.tlog, .bin, .ulg) judged against a scenario.

The logs are written by ``tests/flightlog_writers.py`` (pymavlink packets for the
tlog, the DataFlash and ULog layouts for the others). Golden files hold the exact
report of the committed fixtures in ``tests/flightlogs/``; regenerate both after an
intended change with::

    python tests/flightlog_writers.py
    uavplan check-flight tests/flightlogs/clean.tlog missions/irchel-park.json \
        > tests/golden/check-flight-clean-tlog.txt      # and likewise for CASES
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import scene
from flightlog_writers import (
    BOOT_UNIX,
    fixture_flight,
    fly,
    write_dataflash,
    write_fixtures,
    write_tlog,
    write_ulog,
)
from independent import point_segment_distance

from uavplan.cli import main
from uavplan.flight.judge import check_track
from uavplan.flight.logs import DATAFLASH, TLOG, ULOG, read_track
from uavplan.world.scenario import Origin, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
IRCHEL = "missions/irchel-park.json"
# the missions the SITL logs flew: copies of the bundled ones of 2026-12-14
FLOWN_PLAN = "tests/flightlogs/flown-irchel-park.plan"
FLOWN_WPL = "tests/flightlogs/flown-irchel-park.waypoints"
ORIGIN = Origin(47.397742, 8.545594, 488.0)
WRITERS = {".tlog": write_tlog, ".bin": write_dataflash, ".ulg": write_ulog}

CASES = [
    # (log, extra options, golden stdout, exit code)
    ("tests/flightlogs/clean.tlog", [], "check-flight-clean-tlog.txt", 0),
    ("tests/flightlogs/nfz.tlog", [], "check-flight-nfz-tlog.txt", 4),
    ("tests/flightlogs/bounds.tlog", [], "check-flight-bounds-tlog.txt", 4),
    ("tests/flightlogs/clean.ulg", ["--mission", FLOWN_PLAN, "--altitude",
                                    "relative"], "check-flight-clean-ulg-mission.txt", 0),
    # real SITL flights of the bundled mission (tests/trim_sitl_logs.py says how): ArduPilot
    # flies 0.2 m closer to nfz[1] than the mission's legs (2.02 m) and breaks the 2 m
    ("tests/flightlogs/sitl-ardupilot.tlog", [], "check-flight-sitl-ardupilot-tlog.txt", 4),
    ("tests/flightlogs/sitl-ardupilot.bin", ["--mission", FLOWN_WPL],
     "check-flight-sitl-ardupilot-bin-mission.txt", 4),
    ("tests/flightlogs/sitl-px4.ulg", ["--mission", FLOWN_PLAN],
     "check-flight-sitl-px4-ulg-mission.txt", 0),
]


def run(*args: str):
    return CliRunner().invoke(main, ["check-flight", *map(str, args)])


def scenario_file(tmp_path: Path, **changes) -> Path:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene(**changes)))
    return path


def log_file(tmp_path: Path, waypoints, suffix: str = ".tlog", name: str = "flight",
             **options) -> Path:
    """A log of a 5 m/s, 10 Hz flight along local ``waypoints`` over conftest's scene."""
    path = tmp_path / f"{name}{suffix}"
    WRITERS[suffix](path, fly(np.array(waypoints, dtype=float), ORIGIN, **options))
    return path


def sphere_entry(a, b, center, radius) -> tuple[float, float]:
    """Fractions along a->b where the line meets the sphere (quadratic formula)."""
    d, m = np.subtract(b, a), np.subtract(a, center)
    qa, qb, qc = d @ d, 2 * m @ d, m @ m - radius**2
    root = math.sqrt(qb * qb - 4 * qa * qc)
    return (-qb - root) / (2 * qa), (-qb + root) / (2 * qa)


# --- golden CLI output ---------------------------------------------------------------

@pytest.mark.parametrize(("log", "options", "golden", "code"), CASES)
def test_output_matches_golden(log, options, golden, code, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = run(log, IRCHEL, *options)
    assert result.exit_code == code, result.output
    assert result.stdout == (GOLDEN / golden).read_text()


def test_committed_fixtures_are_what_the_writers_write(tmp_path):
    for path in write_fixtures(tmp_path):
        committed = ROOT / "tests" / "flightlogs" / path.name
        assert committed.read_bytes() == path.read_bytes(), path.name
        assert committed.stat().st_size < 300_000


def test_a_real_flights_tlog_and_dataflash_log_agree():
    """ArduPilot's GLOBAL_POSITION_INT (time_boot_ms) and POS (TimeUS): one clock, one track."""
    scenario = parse_scenario(json.loads((ROOT / IRCHEL).read_text()))
    tlog, dataflash = (check_track(read_track(ROOT / "tests/flightlogs" / name), scenario)
                       for name in ("sitl-ardupilot.tlog", "sitl-ardupilot.bin"))
    assert tlog.track.format == TLOG and dataflash.track.format == DATAFLASH
    for ours, theirs in zip(tlog.zones, dataflash.zones, strict=True):
        assert ours.clearance == pytest.approx(theirs.clearance, abs=0.05)
        assert ours.time == pytest.approx(theirs.time, abs=0.5)
    assert tlog.times == pytest.approx(dataflash.times, abs=0.2)
    assert [z.zone for z in tlog.shortfalls] == [z.zone for z in dataflash.shortfalls] == [1]


def test_sitl_fixtures_are_small():
    for path in (ROOT / "tests" / "flightlogs").glob("sitl-*"):
        assert path.stat().st_size < 300_000, path.name


def test_entering_a_zone_exits_4_naming_zone_time_and_clearance(monkeypatch):
    monkeypatch.chdir(ROOT)
    result = run("tests/flightlogs/nfz.tlog", IRCHEL)
    assert result.exit_code == 4
    (line,) = result.stderr.splitlines()
    assert line.startswith("uavplan: error: flight log tests/flightlogs/nfz.tlog: track enters"
                           " nfz[3] at t=28.7 s (clearance -17.24 m)")
    assert "Traceback" not in result.output


def test_leaving_the_bounds_exits_4(monkeypatch):
    monkeypatch.chdir(ROOT)
    result = run("tests/flightlogs/bounds.tlog", IRCHEL)
    assert result.exit_code == 4
    assert "track leaves the bounds at t=86.0 s and is back at t=94.0 s" in result.stderr


def test_quiet_prints_nothing_but_keeps_the_verdict(monkeypatch):
    monkeypatch.chdir(ROOT)
    clean, bad = run("tests/flightlogs/clean.tlog", IRCHEL, "-q"), run(
        "tests/flightlogs/nfz.tlog", IRCHEL, "-q")
    assert (clean.exit_code, clean.stdout, clean.stderr) == (0, "", "")
    assert bad.exit_code == 4 and bad.stdout == "" and "nfz[3]" in bad.stderr


# --- the three formats ------------------------------------------------------------------

@pytest.mark.parametrize(("suffix", "kind"), [(".tlog", TLOG), (".bin", DATAFLASH),
                                              (".ulg", ULOG)])
def test_each_format_reads_back_the_flight(tmp_path, suffix, kind):
    flight = fixture_flight("clean")
    path = tmp_path / f"f{suffix}"
    WRITERS[suffix](path, flight)
    track = read_track(path)
    assert track.format == kind
    assert len(track) == len(flight)
    np.testing.assert_allclose(track.time, flight[:, 0], atol=1e-3)
    np.testing.assert_allclose(track.lat, flight[:, 1], atol=1e-7)
    np.testing.assert_allclose(track.lon, flight[:, 2], atol=1e-7)
    np.testing.assert_allclose(track.alt, flight[:, 3], atol=1e-3)
    np.testing.assert_allclose(track.relative_alt, flight[:, 4], atol=1e-3)
    if kind == TLOG:  # the record times: when the ground station received each packet
        np.testing.assert_allclose(track.received, BOOT_UNIX + flight[:, 0], atol=1e-6)
    else:
        assert np.isnan(track.received).all()


@pytest.mark.parametrize("suffix", [".bin", ".ulg"])
def test_each_format_finds_the_same_entries(tmp_path, suffix):
    flight = fixture_flight("nfz")
    scenario = parse_scenario(json.loads((ROOT / IRCHEL).read_text()))
    reports = []
    for ext in (".tlog", suffix):
        WRITERS[ext](tmp_path / f"f{ext}", flight)
        reports.append(check_track(read_track(tmp_path / f"f{ext}"), scenario))
    ours, theirs = ([(e.zone, e.time_in, e.time_out, e.clearance) for e in r.entries]
                    for r in reports)
    assert [z for z, *_ in ours] == [z for z, *_ in theirs] == [3, 0, 1, 2, 4]
    np.testing.assert_allclose([v[1:] for v in ours], [v[1:] for v in theirs], atol=0.01)


def test_format_is_told_by_content_not_extension(tmp_path):
    flight = fixture_flight("clean")
    for suffix, kind in ((".tlog", TLOG), (".bin", DATAFLASH), (".ulg", ULOG)):
        path = tmp_path / f"log{suffix}"
        WRITERS[suffix](path, flight)
        renamed = path.rename(tmp_path / f"{kind.split()[-1]}.log.dat")
        assert read_track(renamed).format == kind


# --- the geometry, against independent maths ---------------------------------------------

def test_entry_and_exit_times_are_where_the_line_meets_the_sphere(tmp_path):
    a, b = np.array([5.0, 5.0, 10.0]), np.array([95.0, 90.0, 20.0])
    center, radius = np.array([50.0, 50.0, 15.0]), 12.0
    log = log_file(tmp_path, [[5, 5, 0], a, b, [95, 90, 0]])
    report = check_track(read_track(log), parse_scenario(scene()))
    (entry,) = report.entries
    s_in, s_out = sphere_entry(a, b, center, radius)
    cruise = np.linalg.norm(b - a) / 5.0
    start = 3.0 + 5.0 + 10.0 / 5.0  # boot offset, wait on the ground, climb
    assert entry.zone == 0
    assert entry.time_in == pytest.approx(start + s_in * cruise, abs=0.01)
    assert entry.time_out == pytest.approx(start + s_out * cruise, abs=0.01)
    depth = point_segment_distance(center, a, b) - radius
    assert entry.clearance == pytest.approx(depth, abs=0.01)
    assert report.zones[0].clearance == pytest.approx(depth, abs=0.01)


def test_a_zone_clipped_between_two_samples_is_found(tmp_path):
    # 1 Hz at 20 m/s: samples 20 m apart; the segment dips 1 m into a 5 m sphere
    # whose centre is 10 m from both samples' line ends
    nfz = [{"center": [50, 54, 15], "radius": 5}]
    path = scenario_file(tmp_path, nfz=nfz, start=[5, 50, 15], goal=[95, 50, 15])
    log = log_file(tmp_path, [[10, 50, 0], [10, 50, 15], [90, 50, 15], [90, 50, 0]],
                   speed=20.0, rate=1.0, wait=1.0)
    track = read_track(log)
    result = run(log, path)
    assert result.exit_code == 4, result.output
    assert "track enters nfz[0]" in result.stderr
    report = check_track(track, parse_scenario(json.loads(path.read_text())))
    samples = report.points[report.airborne]
    assert (np.linalg.norm(samples - [50, 54, 15], axis=1) > 5.0).all()  # none inside
    (entry,) = report.entries
    assert report.zones[0].clearance == pytest.approx(-1.0, abs=0.01)
    half = math.sqrt(5**2 - 4**2) / 20.0  # s: half the chord at 20 m/s
    middle = report.zones[0].time
    assert entry.time_in == pytest.approx(middle - half, abs=0.01)
    assert entry.time_out == pytest.approx(middle + half, abs=0.01)
    assert report.zones[0].position == pytest.approx([50, 50, 15], abs=0.02)


def test_time_outside_the_bounds_is_exact(tmp_path):
    path = scenario_file(tmp_path)
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 10], [90, 5, 10], [112, 5, 10], [90, 5, 10],
                              [95, 90, 20], [95, 90, 0]], rate=3.0)
    report = check_track(read_track(log), parse_scenario(json.loads(path.read_text())))
    (excursion,) = report.excursions
    assert report.time_outside == pytest.approx(2 * 12.0 / 5.0, abs=0.01)
    assert excursion.time_back - excursion.time_out == pytest.approx(2 * 12.0 / 5.0, abs=0.01)
    assert excursion.distance == pytest.approx(12.0, abs=0.7)  # at a 3 Hz sample near the tip
    assert run(log, path).exit_code == 4


def test_a_near_pass_below_the_clearance_is_a_shortfall(tmp_path):
    path = scenario_file(tmp_path, clearance=3.0)  # zone at (50, 50, 15) r 12
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 10], [5, 50 - 13.5, 15], [95, 50 - 13.5, 15],
                              [95, 90, 20], [95, 90, 0]])
    result = run(log, path)
    assert result.exit_code == 4, result.output
    assert "track passes nfz[0]" in result.stderr and "(clearance 1.50 m, 3 m required)" \
        in result.stderr
    assert "enters" not in result.output


def test_landing_inside_a_zone_is_still_inside_at_the_end(tmp_path):
    # a zone around the landing spot, reaching the ground; the goal 20 m up is outside it
    path = scenario_file(tmp_path, nfz=[{"center": [95, 60, 0], "radius": 6}])
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 10], [95, 60, 10], [95, 60, 0]])
    result = run(log, path)
    assert result.exit_code == 4, result.output
    (line,) = [x for x in result.stdout.splitlines() if x.startswith("UNSAFE")]
    assert line.startswith("UNSAFE track enters nfz[0] at t=")
    assert line.endswith(" m) and is still inside at the end of the flight")
    # the judged part ends at the first sample 0.5 m or less above the ground
    depth = float(line.split("(clearance ")[1].split(" m)")[0])
    assert -6.0 <= depth <= -5.5
    entry_time = 3.0 + 5.0 + 2.0 + np.hypot(90, 55) / 5.0 + 4.0 / 5.0  # down to 6 m above
    assert f"at t={entry_time:.1f} s" in line


# --- airborne window, ground and altitude reference ---------------------------------------

def test_ground_below_zero_is_tolerated_and_ground_time_is_not_judged(tmp_path):
    # stands 0.3 m "below" z = 0 (an AMSL estimate a little low) before and after
    path = scenario_file(tmp_path)
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 10], [5, 90, 10], [95, 90, 10], [95, 90, 0]],
                   ground=-0.3, home_alt=488.0 - 0.3)
    report = check_track(read_track(log), parse_scenario(json.loads(path.read_text())))
    assert report.times is not None and report.times[0] > 3.0 + 4.9
    assert report.points[0, 2] == pytest.approx(-0.3, abs=0.01)
    assert not report.excursions


@pytest.mark.parametrize(("ground", "inside"), [(-1.5, True), (-0.75, True), (-3.0, False)])
def test_standing_in_a_ground_floored_zone_is_reported_apart(tmp_path, ground, inside):
    """GPS/baro noise puts the standing vehicle up to 2 m below the origin: still inside a
    ground-floored cylinder's footprint (reported as on the ground, not as an entry), and
    the bounds floor tolerates the same 2 m."""
    nfz = [{"shape": "cylinder", "center": [5, 5], "radius": 3, "floor": 0, "ceiling": 4},
           {"center": [50, 50, 15], "radius": 12}]
    path = scenario_file(tmp_path, nfz=nfz)
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 0.2], [20, 5, 0.2], [20, 5, 10],
                              [20, 90, 10], [95, 90, 10], [95, 90, 0]],
                   ground=ground, home_alt=488.0 + ground)
    result = run(log, path)
    stays = [x for x in result.stdout.splitlines() if x.startswith("on the ground inside")]
    assert len(stays) == int(inside)
    if inside:
        assert result.exit_code == 0, result.output
        assert stays[0].startswith("on the ground inside nfz[0]'s footprint t=3.0..")
        assert "bounds: inside throughout" in result.stdout
    else:  # 3 m below: the judged part starts and ends 0.5 m up, 2.5 m below the box floor
        assert result.exit_code == 4, result.output
        assert "track leaves the bounds" in result.stderr and "enters" not in result.output


def test_deeper_below_ground_is_reported(tmp_path):
    path = scenario_file(tmp_path)
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 10], [5, 90, 10], [95, 90, 10], [95, 90, 0]],
                   ground=-3.0, home_alt=488.0 - 3.0)
    result = run(log, path)
    assert result.exit_code == 4
    assert "leaves the bounds" in result.stderr
    clean = run(log, path, "--altitude", "relative")  # above home + origin.alt: on z = 0
    assert clean.exit_code == 0, clean.output


def test_relative_altitude_uses_the_missions_home(tmp_path, monkeypatch):
    # the AMSL altitude is 20 m low (GPS altitude error), relative altitude is right
    monkeypatch.chdir(ROOT)
    flight = fixture_flight("clean")
    flight[:, 3] -= 20.0
    log = tmp_path / "low.tlog"
    write_tlog(log, flight)
    assert run(log, IRCHEL).exit_code == 4
    result = run(log, IRCHEL, "--altitude", "relative", "--mission",
                 FLOWN_WPL)
    assert result.exit_code == 0, result.output
    assert "altitude relative + home 488 m AMSL" in result.stdout
    home = tmp_path / "low-home.waypoints"
    home.write_text((ROOT / FLOWN_WPL).read_text().replace(
        "\t488.0\t", "\t478.0\t", 1))  # planned home 10 m lower: the whole flight is
    low = run(log, IRCHEL, "--altitude", "relative", "--mission", home)
    assert "altitude relative + home 478 m AMSL" in low.stdout
    assert low.exit_code == 4  # ...and the landing is 10 m below the box's floor


def test_relative_altitude_needs_it_in_the_log(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    log = tmp_path / "nohome.ulg"
    write_ulog(log, fixture_flight("clean"), home=False)
    assert run(log, IRCHEL).exit_code == 0
    _one_error_line(run(log, IRCHEL, "--altitude", "relative"), "nohome.ulg",
                    "relative altitude")


def test_a_log_that_never_flies_is_clean_with_a_note(tmp_path):
    path = scenario_file(tmp_path)
    log = log_file(tmp_path, [[5, 5, 0], [5, 5, 0.3], [5, 5, 0]])
    result = run(log, path)
    assert result.exit_code == 0
    assert "not airborne" in result.stdout and "nothing was flown" in result.stdout


def test_deviation_from_the_planned_route(tmp_path):
    from uavplan.mission.formats import read_mission
    from uavplan.mission.safety import flown_route

    scenario = parse_scenario(json.loads((ROOT / IRCHEL).read_text()))
    route = flown_route(read_mission(ROOT / FLOWN_WPL), scenario).points
    flown = route.copy()
    flown[4:6, 2] += 2.0  # two vertices 2 m higher: a 3D deviation only
    flown[7, 0] += 3.0  # one vertex 3 m east
    log = tmp_path / "off.tlog"
    write_tlog(log, fly(flown, scenario.origin))
    report = check_track(read_track(log), scenario, route=route)
    flat = np.array([1.0, 1.0, 0.0])
    expected = [max(min(point_segment_distance(v * scale, a * scale, b * scale)
                        for a, b in zip(route[:-1], route[1:], strict=True)) for v in flown)
                for scale in (flat, np.ones(3))]
    assert expected[0] > 2.0 and expected[1] > expected[0]
    assert report.deviation.horizontal == pytest.approx(expected[0], abs=0.1)
    assert report.deviation.distance == pytest.approx(expected[1], abs=0.1)
    assert check_track(read_track(log), scenario, route=flown).deviation.distance < 0.1


# --- bad logs: exit 2, one line ---------------------------------------------------------

def _one_error_line(result, *fragments: str) -> None:
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith("uavplan: error: ")
    for fragment in fragments:
        assert fragment in line
    assert "Traceback" not in result.output and result.stdout == ""


def test_empty_missing_and_garbage_logs_exit_2(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    empty = tmp_path / "empty.tlog"
    empty.write_bytes(b"")
    _one_error_line(run(empty, IRCHEL), "empty.tlog", "empty")
    _one_error_line(run(tmp_path / "none.tlog", IRCHEL), "none.tlog", "cannot read")
    garbage = tmp_path / "noise.tlog"
    garbage.write_bytes(np.random.default_rng(1).integers(0, 256, 5000, dtype=np.uint8)
                        .tobytes())
    _one_error_line(run(garbage, IRCHEL), "noise.tlog")
    unknown = tmp_path / "notes.txt"
    unknown.write_text("not a log at all\n")
    _one_error_line(run(unknown, IRCHEL), "notes.txt", "not a flight log")
    for suffix, head in ((".bin", b"\xa3\x95\x80"), (".ulg", b"ULog\x01\x12\x35\x01")):
        broken = tmp_path / f"broken{suffix}"
        broken.write_bytes(head + bytes(40))
        _one_error_line(run(broken, IRCHEL), f"broken{suffix}")


def test_a_log_without_positions_names_the_message(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    flight = fixture_flight("clean")[:50]
    tlog = tmp_path / "beats.tlog"
    write_tlog(tlog, flight)
    data = tlog.read_bytes()
    from pymavlink.dialects.v20 import ardupilotmega as mavlink2
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    beats = tmp_path / "only-heartbeats.tlog"
    beats.write_bytes(data[:8] + mav.heartbeat_encode(2, 3, 0, 0, 3).pack(mav))
    _one_error_line(run(beats, IRCHEL), "only-heartbeats.tlog", "no GLOBAL_POSITION_INT")
    nofix = tmp_path / "nofix.ulg"
    flight[:, 1:3] = 0.0
    write_ulog(nofix, flight)
    _one_error_line(run(nofix, IRCHEL), "nofix.ulg", "vehicle_global_position", "no fix")


@pytest.mark.parametrize("suffix", [".tlog", ".bin"])
def test_a_reboot_splits_the_log_into_flights_each_judged(tmp_path, monkeypatch, suffix):
    """Two flights in one log, the clock restarting between them: each judged, exit = worst."""
    monkeypatch.chdir(ROOT)
    clean, bad = fixture_flight("clean"), fixture_flight("nfz")
    bad[:, 0] -= bad[0, 0] - 1.5  # boots again: time since boot starts over at 1.5 s
    both = tmp_path / f"two{suffix}"
    WRITERS[suffix](both, np.vstack([clean, bad]))
    result = run(both, IRCHEL)
    assert result.exit_code == 4, result.output
    heads = [x for x in result.stdout.splitlines() if x.startswith(str(both))]
    assert [h.split(": ")[1] for h in heads] == ["flight 1 of 2", "flight 2 of 2"]
    unsafe = [x for x in result.stdout.splitlines() if x.startswith("UNSAFE")]
    assert unsafe and all(x.startswith("UNSAFE flight 2: track enters nfz[") for x in unsafe)
    twice = tmp_path / f"twice{suffix}"
    again = clean.copy()
    again[:, 0] -= again[0, 0] - 1.5
    WRITERS[suffix](twice, np.vstack([clean, again]))
    result = run(twice, IRCHEL)
    assert result.exit_code == 0, result.output
    assert result.stdout.count("bounds: inside throughout") == 2


def test_positions_of_a_second_system_are_ignored(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    ours, other = tmp_path / "a.tlog", tmp_path / "b.tlog"
    write_tlog(ours, fixture_flight("clean"))
    write_tlog(other, fixture_flight("nfz"), system=2)
    mixed = tmp_path / "mixed.tlog"
    mixed.write_bytes(ours.read_bytes() + other.read_bytes())
    result = run(mixed, IRCHEL)
    assert result.exit_code == 0, result.output
    assert "ignored GLOBAL_POSITION_INT from 2/1" in result.stdout


def test_help_examples_run_on_committed_files(monkeypatch):
    monkeypatch.chdir(ROOT)
    text = CliRunner().invoke(main, ["check-flight", "--help"]).stdout.replace("\\\n", " ")
    examples = [line.split()[2:] for line in text.splitlines()
                if line.strip().startswith("uavplan check-flight ")]
    assert len(examples) == 4
    for argv in examples:
        assert (ROOT / argv[0]).is_file() and (ROOT / argv[1]).is_file(), argv
        result = run(*argv)
        unsafe = "nfz" in argv[0] or "--airspace" in argv
        assert result.exit_code == (4 if unsafe else 0), (argv, result.output)


def test_a_track_straying_more_than_the_track_margin_says_so(monkeypatch):
    """The bounds log flies a different route from the flown mission: far more than the
    1.5 m ArduPilot track margin off its legs; the PX4 flight, 1.30 m, is within it."""
    monkeypatch.chdir(ROOT)
    strayed = run("tests/flightlogs/bounds.tlog", IRCHEL, "--mission", FLOWN_PLAN)
    assert "more than the 1.5 m track margin" in strayed.stdout
    kept = run("tests/flightlogs/sitl-px4.ulg", IRCHEL, "--mission", FLOWN_PLAN)
    assert kept.exit_code == 0 and "track margin" not in kept.stdout
