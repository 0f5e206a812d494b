"""Issue 9, "Bad input": output paths, option values, URLs and JSON out.

Each fault is one ``uavplan: error:`` line on stderr, exit 2, and no file
written, not even a temp file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import scene

from uavplan.cli import main
from uavplan.core.errors import OutputError
from uavplan.core.fileio import check_writable, write_atomic


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _one_error_line(result, code=2, *needles):
    assert result.exit_code == code, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("uavplan: error: "), lines[0]
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_scene_without_zones_writes_rfc8259_json_with_null_clearance(write_scene, tmp_path):
    out = tmp_path / "path.json"
    result = _run("plan", write_scene(scene(nfz=[])), "-q", "-o", out)
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert "Infinity" not in text and "NaN" not in text
    doc = _strict_json(text)
    assert doc["min_clearance"] is None and doc["feasible"] is True


@pytest.mark.parametrize("where", ["missing folder", "file as folder", "output is a folder",
                                   "read-only folder", "name too long"])
def test_unwritable_output_is_one_line_before_planning(where, write_scene, tmp_path):
    path = write_scene(scene())
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir.json").mkdir()
    target = {
        "missing folder": tmp_path / "nope" / "out.json",
        "file as folder": tmp_path / "afile" / "out.json",
        "output is a folder": tmp_path / "adir.json",
        "read-only folder": Path("/sys/uavplan-out.json"),
        "name too long": tmp_path / ("n" * 300 + ".json"),
    }[where]
    if where == "read-only folder" and os.access("/sys", os.W_OK) and os.geteuid() != 0:
        pytest.skip("/sys is writable here")
    before = sorted(p.name for p in tmp_path.iterdir())
    result = _run("plan", path, "-o", target)
    line = _one_error_line(result, 2, "cannot write")
    assert "npso:" not in result.stdout  # refused before planning
    assert sorted(p.name for p in tmp_path.iterdir()) == before, line
    assert list((tmp_path / "adir.json").iterdir()) == []


def test_a_245_byte_name_is_legal_and_written(write_scene, tmp_path):
    out = tmp_path / ("n" * 240 + ".json")
    assert len(out.name.encode()) == 245
    result = _run("plan", write_scene(scene(nfz=[])), "-q", "-o", out)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["scene.json", out.name])


def test_write_atomic_failure_leaves_no_temp_file(tmp_path):
    with pytest.raises(OutputError, match="cannot write"):
        write_atomic(tmp_path / ("n" * 300), "x")
    with pytest.raises(OutputError, match="cannot write"):
        write_atomic(tmp_path / "missing" / "x.json", "x")
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError, match="cannot write"):
        write_atomic(tmp_path / "d", "x")
    assert [p.name for p in tmp_path.iterdir()] == ["d"]
    check_writable(tmp_path / "ok.json")
    assert [p.name for p in tmp_path.iterdir()] == ["d"]


@pytest.mark.parametrize("command", ["plan", "check"])
@pytest.mark.parametrize("what", ["folder", "fifo", "not utf-8"])
def test_input_that_is_no_readable_file_is_one_line(command, what, write_scene, tmp_path):
    bad = tmp_path / ("input.json" if command == "plan" else "input.plan")
    if what == "folder":
        bad.mkdir()
    elif what == "fifo":
        os.mkfifo(bad)  # reading would block forever
    else:
        bad.write_bytes(b"\xff\xfe{}")
    args = ["plan", bad] if command == "plan" else ["check", bad, write_scene(scene())]
    _one_error_line(_run(*args), 2, "cannot read", str(bad))


def test_plot_with_a_non_png_name_exits_2_before_writing(write_scene, tmp_path):
    result = _run("plan", write_scene(scene()), "--plot", tmp_path / "fig.xyz")
    _one_error_line(result, 2, "fig.xyz", ".png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]


OPTIONS = {
    "--timeout nan": ["upload", "m.plan", "--connect", "udpout:127.0.0.1:9", "--timeout", "nan"],
    "--timeout inf": ["upload", "m.plan", "--connect", "udpout:127.0.0.1:9", "--timeout", "inf"],
    "--timeout 1e300": ["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.plan",
                        "--timeout", "1e300"],
    "--baud huge": ["upload", "m.plan", "--connect", "/dev/ttyUSB0", "--baud", "9" * 30],
    "--attempts huge": ["upload", "m.plan", "--connect", "udpout:127.0.0.1:9",
                        "--attempts", "1000000"],
    "--speed inf": ["plan", "S", "-o", "x.plan", "--speed", "inf"],
    "--speed nan": ["plan", "S", "-o", "x.plan", "--speed", "nan"],
    "--acceptance-radius nan": ["plan", "S", "-o", "x.plan", "--acceptance-radius", "nan"],
    "--tolerance inf": ["plan", "S", "-o", "x.plan", "--tolerance", "inf"],
    "--tolerance -1": ["plan", "S", "-o", "x.plan", "--tolerance", "-1"],
    "--max-items 70000": ["plan", "S", "-o", "x.plan", "--max-items", "70000"],
    "--seed -1": ["plan", "S", "--seed", "-1"],
    "--particles 1e9": ["plan", "S", "--particles", "1000000000"],
    "--iterations 1e30": ["plan", "S", "--iterations", "1" + "0" * 30],
    "--handles 1e6": ["plan", "S", "--handles", "1000000"],
    "--samples 1e7": ["plan", "S", "--samples", "10000000"],
    "unknown option": ["plan", "S", "--wind", "3"],
    "missing argument": ["check", "only.plan"],
}


@pytest.mark.parametrize("case", sorted(OPTIONS))
def test_bad_option_values_are_one_line_exit_2(case, write_scene, tmp_path):
    scene_path = write_scene(scene())
    args = [str(scene_path) if a == "S" else a for a in OPTIONS[case]]
    args = [str(tmp_path / a) if a.endswith(".plan") else a for a in args]
    line = _one_error_line(_run(*args), 2)
    flag = case.split()[0]
    if flag.startswith("--"):
        assert flag in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]


@pytest.mark.parametrize("url", [
    "udpout:" + "a" * 100_000 + ":14550",
    "tcp:" + "b" * 64 + ".example:5760",
    "udpin:0.0.0.0:" + "9" * 5000,
    "serial:///dev/ttyUSB0:" + "1" * 5000,
    "udpout:127.0.0.1:14550\x00",
])
def test_hostile_connection_urls_are_one_short_line(url, tmp_path):
    result = _run("download", "--connect", url, "-o", tmp_path / "x.plan", "--timeout", "1")
    line = _one_error_line(result, 2, "malformed connection URL")
    assert len(line) < 400
    assert list(tmp_path.iterdir()) == []


def _plan_text(home, lat=47.3977, alt=10):
    item = {"type": "SimpleItem", "autoContinue": True, "command": 22, "doJumpId": 1,
            "frame": 3, "params": [0, 0, 0, None, lat, 8.5456, alt]}
    return json.dumps({"fileType": "Plan", "version": 1, "mission": {
        "version": 2, "plannedHomePosition": home, "items": [item]}})


BAD_MISSIONS = {
    "NaN home latitude": _plan_text([0, 8.54, 488]).replace("[0, 8.54", "[NaN, 8.54"),
    "NaN home altitude": _plan_text([47.39, 8.54, 0]).replace("8.54, 0]", "8.54, NaN]"),
    "home latitude 95": _plan_text([95, 8.54, 488]),
    "home longitude 200": _plan_text([47.39, 200, 488]),
    "null item latitude": _plan_text([47.39, 8.54, 488], lat=None),
    "null item altitude": _plan_text([47.39, 8.54, 488], alt=None),
}


@pytest.mark.parametrize("case", sorted(BAD_MISSIONS))
def test_check_and_upload_refuse_a_malformed_mission_before_judging_or_connecting(
        case, write_scene, tmp_path, monkeypatch):
    path = tmp_path / "m.plan"
    path.write_text(BAD_MISSIONS[case])
    _one_error_line(_run("check", path, write_scene(scene())), 2, str(path))

    import uavplan.cli.upload as upload_cli

    def no_link(*args, **kwargs):
        raise AssertionError("upload connected with a malformed file")

    monkeypatch.setattr(upload_cli, "upload_mission", no_link)
    _one_error_line(_run("upload", path, "--connect", "udpout:127.0.0.1:9", "--timeout", "1"),
                    2, str(path))


def test_library_warnings_do_not_reach_stderr(monkeypatch, tmp_path):
    """Last resort: a RuntimeWarning deep in a library is filtered by the CLI entry."""
    import warnings

    import uavplan.cli.check as check_cli
    from uavplan.core.errors import ScenarioError

    def warn_then_fail(path, **_options):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        raise ScenarioError(f"{path}: planted fault")

    monkeypatch.setattr(check_cli, "load_scenario", warn_then_fail)
    mission = Path(__file__).resolve().parents[1] / "missions" / "irchel-park.plan"
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        result = _run("check", mission, tmp_path / "s.json")
    line = _one_error_line(result, 2, "planted fault")
    assert "RuntimeWarning" not in result.stderr and "overflow" not in line


def test_download_refuses_to_write_what_no_reader_would_accept(monkeypatch, tmp_path):
    """A vehicle sending a NaN altitude gets one line, not a ValueError from json."""
    import math

    import uavplan.cli.download as download_cli
    from uavplan.mission.item import MissionItem
    from uavplan.mission.model import Home, Mission

    item = MissionItem(seq=0, frame=6, command=16, x=473977000, y=85456000, z=math.nan)
    vehicle = Mission(items=[item], home=Home(47.3977, 8.5456, 488.0))
    monkeypatch.setattr(download_cli, "download_mission", lambda *a, **k: vehicle)
    for name in ("got.plan", "got.waypoints"):
        result = _run("download", "--connect", "udpout:127.0.0.1:9", "-o", tmp_path / name)
        _one_error_line(result, 2, "not written: mission item 0: altitude must be a finite")
    assert list(tmp_path.iterdir()) == []
