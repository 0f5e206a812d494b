"""Every bad scenario gets one line on stderr naming file and field, exit 2, no file."""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import pytest
from click.testing import CliRunner
from conftest import scene

from uavplan.cli import main


def _drop(key):
    data = scene()
    del data[key]
    return data


def _nan_text(old: str, new: str) -> str:
    """A scenario as JSON text with ``old`` replaced by ``new`` (JSON allows NaN here)."""
    text = json.dumps(scene())
    assert old in text
    return text.replace(old, new)


def _set(path, value):
    data = copy.deepcopy(scene())
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return data


BAD = {
    "empty file": ("", "empty"),
    "not json": ("{ nope", "not valid JSON"),
    "not an object": ("[1, 2]", "expected a JSON object"),
    "missing key": (_drop("goal"), "goal: missing required key"),
    "unknown key": (scene(wind=3), "wind: unknown key"),
    "wrong type": (_set(["start"], "here"), "start: expected a list of 3 numbers"),
    "wrong length": (_set(["goal"], [1, 2]), "goal: expected a list of 3 numbers"),
    "NaN": (_nan_text('"lat": 47.397742', '"lat": NaN'), "origin.lat: expected a finite"),
    "nan in vector": (_nan_text('"start": [5, 5, 10]', '"start": [5, NaN, 10]'), "start[1]:"),
    "infinity": (_nan_text('"radius": 12', '"radius": Infinity'), "nfz[0].radius: expected a"),
    "radius zero": (_set(["nfz", 0, "radius"], 0), "nfz[0].radius: must be > 0"),
    "radius negative": (_set(["nfz", 0, "radius"], -3), "nfz[0].radius: must be > 0"),
    "lat": (_set(["origin", "lat"], 91.0), "origin.lat: latitude 91"),
    "lon": (_set(["origin", "lon"], -180.5), "origin.lon: longitude -180.5"),
    "bounds inverted": (_set(["bounds", "min"], [0, 200, 0]), "bounds: min[1] = 200"),
    "start outside": (_set(["start"], [-1, 5, 10]), "start: [-1, 5, 10] is outside the bounds"),
    "goal outside": (_set(["goal"], [95, 90, 41]), "goal: [95, 90, 41] is outside the bounds"),
    "start in nfz": (_set(["start"], [50, 50, 20]), "start: [50, 50, 20] is inside nfz[0]"),
    "goal in clearance": (_set(["goal"], [50, 50, 27.5]), "goal: [50, 50, 27.5] is inside nfz[0]"),
    "unknown algorithm": (_set(["planner", "algorithm"], "gpso"), "unknown algorithm 'gpso'"),
    "zero particles": (_set(["planner", "particles"], 0), "planner.particles: must be >= 1"),
    "negative iterations": (_set(["planner", "iterations"], -5), "planner.iterations: must be"),
    "unknown planner key": (_set(["planner", "speed"], 1), "planner.speed: unknown key"),
    # issue 9: numbers JSON allows but floats do not, unknown nested keys, work limits
    "400-digit integer": (_nan_text('"start": [5, 5, 10]', '"start": [5, ' + "9" * 400 + ', 10]'),
                          "start[1]: a 400-digit integer is far out of range"),
    "5000-digit integer": (_nan_text('"radius": 12', '"radius": ' + "1" * 5000),
                           "nfz[0].radius: a 5000-digit integer is far out of range"),
    "10000-deep nesting": ('{"name": ' + "[" * 10000 + "]" * 10000 + "}", "nested too deeply"),
    "1e308 coordinate": (_set(["bounds", "max"], [1e308, 100, 40]),
                         "bounds.max[0]: 1e+308 m is outside [-1e+06, 1e+06] m"),
    "huge radius": (_set(["nfz", 0, "radius"], 1e300), "nfz[0].radius: radius (m) 1e+300"),
    "huge clearance": (_set(["clearance"], 1e7), "clearance: clearance (m) 1e+07 is outside"),
    "origin alt": (_set(["origin", "alt"], 1e6), "origin.alt: altitude (m AMSL) 1e+06"),
    "origin alt NaN": (_nan_text('"alt": 488.0', '"alt": NaN'), "origin.alt: expected a finite"),
    "unknown origin key": (_set(["origin", "height"], 3), "origin.height: unknown key"),
    "unknown bounds key": (_set(["bounds", "mid"], [1, 1, 1]), "bounds.mid: unknown key"),
    "unknown nfz key": (_set(["nfz", 0, "radius_m"], 3), "nfz[0].radius_m: unknown key"),
    "duplicate key": (_nan_text('"lat": 47.397742', '"lat": 1, "lat": 47.397742'),
                      "lat: duplicate key"),
    "duplicate top key": (_nan_text('"clearance": 1.0', '"clearance": 1.0, "clearance": 9'),
                          "clearance: duplicate key"),
    # issue 15: a duplicate deep in the file is named by its path, not its key alone
    "deep duplicate key": (json.dumps(scene(nfz=[{"center": [10 + i, 80, 30], "radius": 1}
                                                 for i in range(22)])).replace(
        '"center": [31, 80, 30]', '"center": [31, 80, 30], "center": [31, 80, 31]'),
        "scene.json: nfz[21].center: duplicate key"),
    # issue 15: a scene 700 km out planned, then failed at export: refused at load
    "700 km out": (scene(bounds={"min": [700_000, 0, 0], "max": [700_100, 100, 40]},
                         start=[700_005, 5, 10], goal=[700_095, 90, 20], nfz=[]),
                   "bounds: the box reaches 700.1 km from the origin, more than the 200 km"),
    "particles 1e9": (_set(["planner", "particles"], 10**9),
                      "planner.particles: 1000000000 is more than the largest accepted, 10000"),
    "iterations 1e30": (_set(["planner", "iterations"], 10**30),
                        "planner.iterations: a 31-digit integer is far out of range"),
    "iterations float": (_set(["planner", "iterations"], 1e9),
                         "planner.iterations: expected an integer"),
    "handles 1e6": (_set(["planner", "handles"], 10**6), "largest accepted, 50"),
    "samples 1e7": (_set(["planner", "samples"], 10**7), "largest accepted, 5000"),
    "swarm too big": (_set(["planner", "particles"], 10_000) | {"planner": {
        "particles": 10_000, "samples": 5_000}}, "particles x samples = 10000 x 5000"),
    "negative seed": (_set(["planner", "seed"], -1), "planner.seed: -1 is outside 0..2**64-1"),
    "seed too big": (_set(["planner", "seed"], 2**64), "planner.seed: 18446744073709551616"),
}


def _run(*args, cwd):
    """The CLI in a real child process, as a user or script runs it."""
    return subprocess.run(
        [sys.executable, "-m", "uavplan", *args], capture_output=True, text=True, cwd=cwd
    )


def _run_inline(*args):
    """The CLI in this process (fast); same exit codes and streams."""
    return CliRunner().invoke(main, list(args))


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenario_exits_2_with_one_line(case, write_scene, tmp_path):
    content, expected = BAD[case]
    path = write_scene(content)
    out = tmp_path / "out.json"
    result = _run_inline("plan", str(path), "-o", str(out))
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert str(path) in lines[0]
    assert expected in lines[0]
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["scene.json"]


def test_bad_scenario_in_child_process_has_no_traceback(write_scene, tmp_path):
    path = write_scene(_set(["nfz", 0, "radius"], -1))
    proc = _run("plan", str(path), "-o", str(tmp_path / "out.json"), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("uavplan: error: ")
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_missing_file_exits_2(tmp_path):
    result = _run_inline("plan", str(tmp_path / "nope.json"))
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "nope.json" in result.stderr


def test_bad_cli_algorithm_exits_2(write_scene):
    result = _run_inline("plan", str(write_scene(scene())), "-a", "gpso")
    assert result.exit_code == 2
    assert "gpso" in result.stderr


def test_bad_cli_particles_exits_2(write_scene):
    result = _run_inline("plan", str(write_scene(scene())), "--particles", "0")
    assert result.exit_code == 2
    assert "--particles" in result.stderr


def test_unknown_output_extension_exits_2(write_scene, tmp_path):
    out = tmp_path / "out.xyz"
    result = _run_inline("plan", str(write_scene(scene())), "-o", str(out))
    assert result.exit_code == 2
    assert "out.xyz" in result.stderr
    assert not out.exists()


def test_python_callers_huge_integers_are_a_scenario_error_not_overflow():
    from uavplan import parse_scenario
    from uavplan.core.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"start\[0\]: a 401-digit integer is far out"):
        parse_scenario(_set(["start"], [10**400, 5, 10]))
    with pytest.raises(ScenarioError, match=r"nfz\[0\]\.radius: a \d+-digit integer"):
        parse_scenario(_set(["nfz", 0, "radius"], 10**6000))
    with pytest.raises(ScenarioError, match=r"planner\.particles: a \d+-digit integer"):
        parse_scenario(scene()).with_planner(particles=10**6000)
