"""Reading logs as people have them: junk, late packets, GPS-only sources (issue 19).

The logs are written by ``tests/flightlog_writers.py``; each test reads the same
bytes with the reference reader (pymavlink's ``mavutil.mavlink_connection``,
``DFReader``) as well as through uavplan.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from flightlog_writers import (
    GPS_LAYOUTS,
    fixture_flight,
    write_dataflash,
    write_dataflash_gps,
    write_tlog,
    write_tlog_gps,
    write_ulog_gps,
)

from uavplan.cli import main
from uavplan.flight.logs import FlightLogError, read_flights, read_track

ROOT = Path(__file__).resolve().parents[1]
IRCHEL = str(ROOT / "missions" / "irchel-park.json")


def run(*args):
    return CliRunner().invoke(main, ["check-flight", *map(str, args)])


def reference_positions(path: Path) -> np.ndarray:
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(path))
    rows = []
    while (msg := log.recv_match(type="GLOBAL_POSITION_INT")) is not None:
        rows.append((msg.time_boot_ms / 1e3, msg.lat * 1e-7, msg.lon * 1e-7))
    log.close()
    return np.array(rows)


def test_junk_between_records_is_skipped_and_counted(tmp_path):
    flight = fixture_flight("clean")
    parts = []
    for k, piece in enumerate(np.array_split(flight, 3)):
        write_tlog(tmp_path / f"{k}.tlog", piece)
        parts.append((tmp_path / f"{k}.tlog").read_bytes())
    rng = np.random.default_rng(5)
    junk = [rng.integers(0, 0xF0, size, dtype=np.uint8).tobytes() for size in (37, 100, 61)]
    torn = parts[2][:-5]  # the last packet loses its checksum and 3 payload bytes
    log = tmp_path / "junk.tlog"
    log.write_bytes(junk[0] + parts[0] + junk[1] + parts[1] + junk[2] + torn)
    track = read_track(log)
    theirs = reference_positions(log)
    assert len(track) == len(theirs) == len(flight) - 1
    np.testing.assert_allclose(track.time, theirs[:, 0])
    np.testing.assert_allclose(track.lat, flight[:-1, 1], atol=1e-9)
    # the torn last record runs to the end of the file: a record (damaged), not junk
    assert f"skipped {sum(map(len, junk))} bytes of junk in 3 places" in " ".join(track.notes)
    assert any("1 damaged GLOBAL_POSITION_INT packets skipped" in n for n in track.notes)
    result = run(log, IRCHEL)
    assert result.exit_code == 0, result.output
    assert "junk" in result.stdout
    renamed = log.rename(tmp_path / "junk.dat")  # told by content, junk first
    assert read_track(renamed).format == "MAVLink telemetry log"
    noise = tmp_path / "noise.dat"  # random bytes hold STX bytes, not checked records
    noise.write_bytes(np.random.default_rng(3).integers(0, 256, 70_000, np.uint8).tobytes())
    with pytest.raises(FlightLogError, match="not a flight log"):
        read_track(noise)


def test_packets_arriving_late_are_put_in_order_not_a_reboot(tmp_path):
    flight = fixture_flight("clean")
    order = np.arange(len(flight))
    order = np.concatenate([order[:600], order[603:615], order[600:603], order[615:]])
    # samples 600..602 arrive after 614: 1.2 s late
    log = tmp_path / "late.tlog"
    write_tlog(log, flight[order])
    (track,) = read_flights(log)
    np.testing.assert_allclose(track.time, flight[:, 0], atol=1e-6)
    assert any("3 GLOBAL_POSITION_INT samples arrived late" in n for n in track.notes)
    assert run(log, IRCHEL).exit_code == 0


def _fix_types(n: int) -> np.ndarray:
    fix = np.full(n, 3)
    fix[:30], fix[30:45], fix[500:504] = 0, 2, 1  # no fix, a 2D fix, a dropout mid-flight
    return fix


def test_a_tlog_with_only_gps_raw_int_uses_its_3d_fixes(tmp_path):
    flight = fixture_flight("clean")
    fix = _fix_types(len(flight))
    flight[fix == 0, 1:3] = 0.0  # no fix: no position either
    log = tmp_path / "gps.tlog"
    write_tlog_gps(log, flight, fix)
    (track,) = read_flights(log)
    assert track.message == "GPS_RAW_INT"
    np.testing.assert_allclose(track.time, flight[fix >= 3, 0], atol=1e-6)
    result = run(log, IRCHEL)
    assert result.exit_code == 0, result.output
    assert "GPS_RAW_INT samples (GPS)" in result.stdout
    assert f"{int(((fix > 0) & (fix < 3)).sum())} GPS_RAW_INT samples without a 3D fix" \
        in result.stdout
    assert "dropped 30 GPS_RAW_INT samples without a position" in result.stdout


@pytest.mark.parametrize("layout", GPS_LAYOUTS)
def test_a_dataflash_log_with_gps_but_no_pos(tmp_path, layout):
    """ArduCopter 3.3 / ArduPlane 3.1 logs have GPS (boot time in T, ms) and no POS."""
    from pymavlink import DFReader

    flight = fixture_flight("nfz")
    fix = _fix_types(len(flight))
    log = tmp_path / f"gps-{layout}.bin"
    write_dataflash_gps(log, flight, fix, layout)
    reference = DFReader.DFReader_binary(str(log))
    theirs = []
    while (msg := reference.recv_match(type="GPS")) is not None:
        theirs.append((msg.Status, msg.Lat, msg.Alt))
    theirs = np.array(theirs)
    (track,) = read_flights(log)
    assert track.message == "GPS" and len(track) == int((theirs[:, 0] >= 3).sum())
    np.testing.assert_allclose(track.lat, theirs[theirs[:, 0] >= 3, 1])
    np.testing.assert_allclose(track.time, flight[fix >= 3, 0], atol=1e-6)
    result = run(log, IRCHEL)
    assert result.exit_code == 4, result.output
    assert "GPS samples (GPS)" in result.stdout and "track enters nfz[3]" in result.stderr


def test_a_ulog_with_only_sensor_gps_uses_its_3d_fixes(tmp_path):
    """PX4 v1.14+ sensor_gps (latitude_deg ... double), read back by pyulog directly."""
    from pyulog import ULog

    flight = fixture_flight("nfz")
    fix = _fix_types(len(flight))
    log = tmp_path / "gps.ulg"
    write_ulog_gps(log, flight, fix)
    data = ULog(str(log)).get_dataset("sensor_gps").data
    fixed = data["fix_type"] >= 3
    (track,) = read_flights(log)
    assert track.message == "sensor_gps"
    np.testing.assert_array_equal(track.lat, data["latitude_deg"][fixed])
    np.testing.assert_array_equal(track.alt, data["altitude_msl_m"][fixed])
    result = run(log, IRCHEL)
    assert result.exit_code == 4, result.output
    assert "sensor_gps samples (GPS)" in result.stdout and "track enters nfz[3]" in result.stderr


def test_gps_without_any_3d_fix_is_refused_saying_so(tmp_path):
    flight = fixture_flight("clean")[:100]
    log = tmp_path / "2d.tlog"
    write_tlog_gps(log, flight, np.full(len(flight), 2))
    result = run(log, IRCHEL)
    assert result.exit_code == 2
    assert result.stderr.strip().endswith("none of the 100 GPS_RAW_INT messages has a 3D fix:"
                                          " the log holds no position to judge")


def test_gps_and_fused_copies_of_a_flight_give_the_same_verdict(tmp_path):
    """The same findings from the fixture written as GPS-only as from its fused copy."""
    flight = fixture_flight("nfz")
    fused, gps = tmp_path / "f.tlog", tmp_path / "g.tlog"
    write_tlog(fused, flight)
    write_tlog_gps(gps, flight, np.full(len(flight), 3))
    a, b = run(fused, IRCHEL), run(gps, IRCHEL)
    assert a.exit_code == b.exit_code == 4
    assert a.stderr.split(": ", 3)[3] == b.stderr.split(": ", 3)[3]


def test_junk_inside_a_dataflash_record_is_skipped_quietly(tmp_path):
    """123 junk bytes in the middle of a POS record: DFReader slides over them and reads
    one damaged POS with a time of 4.8e12 s; uavplan drops that sample as a time glitch,
    reports the skipped bytes, and nothing leaks onto stderr (DFReader's compiled indexer
    prints 'bad header' lines on file descriptor 2)."""
    from pymavlink import DFReader

    flight = fixture_flight("clean")
    whole = tmp_path / "whole.bin"
    write_dataflash(whole, flight)
    data = whole.read_bytes()
    middle = len(data) // 2 + 5
    junk = np.random.default_rng(2).integers(0, 0xA0, 123, dtype=np.uint8).tobytes()
    log = tmp_path / "junk.bin"
    log.write_bytes(data[:middle] + junk + data[middle:])
    reference = DFReader.DFReader_binary(str(log))
    times = []
    while (msg := reference.recv_match(type="POS")) is not None:
        times.append(msg.TimeUS / 1e6)
    assert max(times) > 1e9  # the damaged record DFReader read
    (track,) = read_flights(log)
    assert len(track) == len(times) - 1 and track.time.max() < 200
    result = run(log, IRCHEL)
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    assert "skipped 123 bad bytes in 1 place (DFReader)" in result.stdout
    assert "dropped 1 POS samples with an impossible time" in result.stdout


def test_the_benchmark_log_is_judged(tmp_path):
    """scripts/bench_flightlog.py on 1 minute: the generated tlog is read and judged clean
    (the bench's figures are its own business; this keeps the script working)."""
    import subprocess
    import sys

    log = tmp_path / "minute.tlog"
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "bench_flightlog.py"),
                           "--minutes", "1", "--keep", str(log)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "exit 0" in done.stdout and "600 GLOBAL_POSITION_INT" in done.stdout
    (track,) = read_flights(log)
    assert len(track) == 600 and any("junk" in n for n in track.notes)
