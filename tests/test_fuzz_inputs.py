"""Seeded fuzz run over the bad-input classes of issue 9 for plan, check, upload, download.

A fixed generator (``random.Random(SEED)``) mutates valid scenarios, ``.plan`` and
``.waypoints`` files, option values, connection URLs and output paths. Every case
must end with an expected exit code (never 1), no traceback, exactly one
``uavplan: error:`` line on stderr when it fails, within its time limit, and with
every file in its folder unchanged (a pre-existing output included) unless it
succeeded. Most cases run in this process through click's CliRunner, with library
RuntimeWarnings turned into errors (so a warning the inputs' bounds should have
prevented fails the case instead of being filtered away); a few run as real
processes against a UDP port nobody listens on.
"""

from __future__ import annotations

import copy
import hashlib
import json
import random
import signal
import subprocess
import sys
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import pytest
from click.testing import CliRunner

import uavplan.cli
import uavplan.cli.upload as upload_cli
from uavplan.cli import main
from uavplan.core.errors import LinkTimeoutError
from uavplan.mission.formats import MissionFileError, read_mission

SEED = 2026
ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"
SCENARIO_CASES = 300
MISSION_CASES = 150  # per format, each run through check and upload
OPTION_CASES = 120
CASE_SECONDS = 15  # a case taking longer is a hang

BASE_SCENE = {
    "name": "fuzz",
    "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
    "bounds": {"min": [0, 0, 0], "max": [100, 100, 40]},
    "start": [5, 5, 10],
    "goal": [95, 90, 20],
    "nfz": [{"center": [50, 50, 15], "radius": 12}, {"center": [20, 70, 10], "radius": 6}],
    "clearance": 1.0,
    "planner": {"algorithm": "npso", "particles": 8, "iterations": 3, "seed": 1},
}

# JSON texts a hostile or broken writer may put where a number belongs
HOSTILE_JSON = ["NaN", "Infinity", "-Infinity", "1e308", "-1e308", "1e39", "9" * 400,
                "1" * 5000, "-1", "0", "1e-320", "-0.0", "70000", "4294967296", "2.5",
                '"12"', "null", "true", "[]", "{}", "[1, 2, 3]", '"' + "x" * 300 + '"']
# tokens a .waypoints column may hold
HOSTILE_TOKENS = ["nan", "-nan", "inf", "-inf", "1e39", "1e308", "99999999999", "-1", "70000",
                  "65536", "256", "2", "abc", "0x10", "1_000", "9" * 5000, "1.5", "", "\x00"]
SCENE_OUTPUTS = ["out.json", "out.plan", "out.waypoints", "out.geojson"]


@contextmanager
def _time_limit(seconds: int, what: str):
    def expire(signum, frame):
        raise TimeoutError(f"{what}: no answer within {seconds} s (hang)")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _snapshot(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha1(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


class Runner:
    """Runs one case in process and checks the rules every case obeys."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.cli = CliRunner()
        self.count = 0
        self.codes: dict[int, int] = {}

    def run(self, args: list[str], allowed: set[int], what: str):
        before = _snapshot(self.folder)
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            with _time_limit(CASE_SECONDS, what):
                result = self.cli.invoke(main, args)
        self.count += 1
        self.codes[result.exit_code] = self.codes.get(result.exit_code, 0) + 1
        context = f"{what}: exit {result.exit_code}\nstderr: {result.stderr[:600]}"
        if result.exception is not None and not isinstance(result.exception, SystemExit):
            raise AssertionError(f"{context}\nraised {result.exception!r}") from result.exception
        assert result.exit_code in allowed and result.exit_code != 1, context
        assert "Traceback" not in result.output, context
        if result.exit_code != 0:
            lines = result.stderr.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("uavplan: error: "), context
            assert _snapshot(self.folder) == before, f"{context}\nfiles changed"
        return result


@pytest.fixture
def runner(tmp_path, monkeypatch):
    monkeypatch.setattr(uavplan.cli, "SILENCE_WARNINGS", False)
    monkeypatch.chdir(tmp_path)
    return Runner(tmp_path)


# -- scenario mutations -------------------------------------------------------------


def _leaves(value, path=()):
    """Paths of every number in a decoded JSON value."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _leaves(item, (*path, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _leaves(item, (*path, i))
    elif isinstance(value, int | float) and not isinstance(value, bool):
        yield path


def _objects(value, path=()):
    if isinstance(value, dict):
        yield path
        for key, item in value.items():
            yield from _objects(item, (*path, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _objects(item, (*path, i))


def _set_raw(data, path, raw: str) -> str:
    """JSON text of ``data`` with the value at ``path`` replaced by the raw text ``raw``."""
    marker = "__FUZZ_MARKER__"
    copied = copy.deepcopy(data)
    target = copied
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = marker
    return json.dumps(copied).replace(f'"{marker}"', raw)


def _mutate_json(rng: random.Random, data) -> str:
    """One hostile variant of the JSON document ``data`` (as text)."""
    text = json.dumps(data)
    move = rng.choice(["number", "number", "number", "unknown key", "duplicate key", "drop key",
                       "truncate", "garbage", "deep", "type"])
    if move == "number":
        return _set_raw(data, rng.choice(list(_leaves(data))), rng.choice(HOSTILE_JSON))
    if move == "type":
        objects = [p for p in _objects(data) if p]
        return _set_raw(data, rng.choice(objects), rng.choice(HOSTILE_JSON))
    if move == "unknown key":
        copied = copy.deepcopy(data)
        target = copied
        for key in rng.choice(list(_objects(copied))):
            target = target[key]
        target[rng.choice(["wind", "x", "lat2", "", "\u00e9"])] = 1
        return json.dumps(copied)
    if move == "duplicate key":
        key = rng.choice(['"lat"', '"radius"', '"start"', '"particles"', '"version"',
                          '"command"', '"min"'])
        if key in text:
            at = text.index(key)
            return text[:at] + key + ": 0, " + text[at:]
        return text.replace("{", '{"a": 1, "a": 2, ', 1)
    if move == "drop key":
        copied = copy.deepcopy(data)
        holders = [p for p in _objects(copied) if _get(copied, p)]
        target = _get(copied, rng.choice(holders))
        del target[rng.choice(sorted(target))]
        return json.dumps(copied)
    if move == "truncate":
        return text[: rng.randrange(len(text))]
    if move == "garbage":
        at = rng.randrange(len(text))
        junk = "".join(rng.choice("{}[]:,\"\\\x00\u2028 ez1-.") for _ in range(rng.randint(1, 5)))
        return text[:at] + junk + text[at:]
    depth = rng.choice([1000, 10_000, 100_000])
    return text.replace('"fuzz"', "[" * depth + "]" * depth, 1).replace(
        '"QGroundControl"', "[" * depth + "]" * depth, 1)


def _get(data, path):
    for key in path:
        data = data[key]
    return data


# the named scenario classes, whatever the generator draws
NAMED_SCENES = [
    (("start", 1), "9" * 400), (("nfz", 0, "radius"), "1" * 5000), (("bounds", "max", 0), "1e308"),
    (("origin", "lat"), "NaN"), (("clearance",), "Infinity"), (("planner", "particles"), "1e9"),
    (("planner", "particles"), "1000000000"), (("planner", "iterations"), "1" + "0" * 30),
    (("planner", "seed"), "-1"), (("planner", "iterations"), "1000000000"),
    (("origin",), '{"lat": 1, "lon": 2, "alt": 3, "x": 4}'),
    (("bounds",), '{"min": [0, 0, 0], "max": [100, 100, 40], "mid": 1}'),
    (("nfz", 0), '{"center": [50, 50, 15], "radius": 12, "height": 3}'),
    (("planner",), '{"handles": 1000000}'), (("planner",), '{"samples": 10000000}'),
    (("origin",), '{"lat": 1, "lat": 2, "lon": 2, "alt": 3}'),
    (("name",), "[" * 10_000 + "]" * 10_000),
]


def _scenes(rng: random.Random):
    for case in range(SCENARIO_CASES):
        yield case, _mutate_json(rng, BASE_SCENE)
    for case, (path, raw) in enumerate(NAMED_SCENES, start=SCENARIO_CASES):
        yield case, _set_raw(BASE_SCENE, path, raw)


def test_fuzz_plan_scenarios(runner):
    rng = random.Random(SEED)
    for case, text in _scenes(rng):
        scene = runner.folder / "scene.json"
        scene.write_text(text, encoding="utf-8", errors="surrogatepass")
        output = rng.choice(SCENE_OUTPUTS)
        (runner.folder / output).write_text("old\n")  # must survive every failure
        allowed = {0, 2, 3, 4} if case < SCENARIO_CASES else {2}
        runner.run(["plan", "scene.json", "-q", "-o", output], allowed,
                   f"scenario case {case} ({text[:160]!r}) -> {output}")
        for name in SCENE_OUTPUTS:
            (runner.folder / name).unlink(missing_ok=True)
    assert runner.count == SCENARIO_CASES + len(NAMED_SCENES)
    assert runner.codes.get(2, 0) > SCENARIO_CASES // 2  # most mutations are faults


# -- mission file mutations ---------------------------------------------------------


def _mutate_waypoints(rng: random.Random, text: str) -> str:
    lines = text.splitlines()
    move = rng.choice(["token", "token", "token", "columns", "seq", "truncate", "rows",
                       "header"])
    k = rng.randrange(1, len(lines))
    fields = lines[k].split("\t")
    if move == "token":
        fields[rng.randrange(len(fields))] = rng.choice(HOSTILE_TOKENS)
    elif move == "columns":
        fields = fields[: rng.randrange(len(fields))] if rng.random() < 0.5 else fields + ["0"]
    elif move == "seq":
        fields[0] = str(int(fields[0]) + rng.choice([-1, 1, 2]))
    elif move == "truncate":
        return text[: rng.randrange(len(text))]
    elif move == "rows":
        return "\n".join(lines + [lines[-1]] * rng.choice([1, 3])) + "\n"
    else:
        lines[0] = rng.choice(["QGC WPL 120", "", "QGC WPL 110 extra", "\ufeffQGC WPL 11"])
        return "\n".join(lines) + "\n"
    lines[k] = "\t".join(fields)
    return "\n".join(lines) + "\n"


def _bad_missions(rng: random.Random):
    plan = json.loads((MISSIONS / "irchel-park.plan").read_text())
    waypoints = (MISSIONS / "irchel-park.waypoints").read_text()
    for case in range(MISSION_CASES):
        yield f"plan {case}", "m.plan", _mutate_json(rng, plan)
        yield f"waypoints {case}", "m.waypoints", _mutate_waypoints(rng, waypoints)
    # the named cases, whatever the generator drew
    home = plan["mission"]["plannedHomePosition"]
    yield "NaN home", "m.plan", _set_raw(plan, ("mission", "plannedHomePosition", 0), "NaN")
    yield "null item lat", "m.plan", _set_raw(plan, ("mission", "items", 1, "params", 4), "null")
    yield "home lat 95", "m.plan", _set_raw(plan, ("mission", "plannedHomePosition", 0), "95")
    yield "home lon 200", "m.plan", _set_raw(plan, ("mission", "plannedHomePosition", 1), "200")
    yield "command 70000", "m.plan", _set_raw(plan, ("mission", "items", 1, "command"), "70000")
    yield "command -1", "m.plan", _set_raw(plan, ("mission", "items", 1, "command"), "-1")
    yield "version 3", "m.plan", _set_raw(plan, ("version",), "3")
    many = copy.deepcopy(plan)
    many["mission"]["items"] = many["mission"]["items"][1:2] * 100_000
    yield "100000 items", "m.plan", json.dumps(many)
    assert home


def test_fuzz_check_and_upload_mission_files(runner, monkeypatch):
    connected = []

    def no_vehicle(mission, url, **options):
        connected.append(url)
        raise LinkTimeoutError("no vehicle (fuzz stub)")

    monkeypatch.setattr(upload_cli, "upload_mission", no_vehicle)
    scenario = str(MISSIONS / "irchel-park.json")
    rng = random.Random(SEED + 1)
    for what, name, text in _bad_missions(rng):
        path = runner.folder / name
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        try:
            read_mission(path)
            valid = True
        except MissionFileError:
            valid = False
        runner.run(["check", name, scenario], {0, 2, 4} if valid else {2}, f"check {what}")
        connected.clear()
        runner.run(["upload", name, "--connect", "udpout:127.0.0.1:9", "--timeout", "1"],
                   {6} if valid else {2}, f"upload {what}")
        assert bool(connected) == valid, f"upload {what}: connected with a malformed file"
        path.unlink()
    assert runner.codes.get(2, 0) > MISSION_CASES


# -- option values, URLs, output paths ------------------------------------------------

HOSTILE_VALUES = ["nan", "-nan", "inf", "-inf", "1e308", "-1", "0", "1e-320", "abc", "",
                  "9" * 400, "1" * 5000, "0x10", "1e30"]
PLAN_OPTIONS = ["--particles", "--iterations", "--seed", "--handles", "--samples", "--speed",
                "--acceptance-radius", "--tolerance", "--max-items"]
LINK_OPTIONS = ["--timeout", "--baud", "--attempts", "--item-copies"]
HOSTILE_URLS = [
    "udpout:" + "a" * 100_000 + ":14550", "udpin:0.0.0.0:" + "9" * 5000, "udpin::14550",
    "tcp:127.0.0.1:0", "tcp:127.0.0.1:65536", "udp:127.0.0.1:14550", "http://x:1",
    "udpout:127.0.0.1:14550\x00", "udpout:\u00e9t\u00e9:14550", "udpout:-x-:1", "",
    " ", "serial:///dev/ttyUSB0:" + "1" * 5000, "serial:///dev/ttyUSB0:0", "tcpout://:5760",
    "udpout:" + "b" * 64 + ".c:1", "udpout:[::1]:14550", "COM0x", "\n",
]


def test_fuzz_option_values_urls_and_output_paths(runner, monkeypatch):
    monkeypatch.setattr(upload_cli, "upload_mission", _refuse_link)
    scene = runner.folder / "scene.json"
    scene.write_text(json.dumps(BASE_SCENE))
    mission = runner.folder / "m.plan"
    mission.write_text((MISSIONS / "irchel-park.plan").read_text())
    rng = random.Random(SEED + 2)
    for case in range(OPTION_CASES):
        value = rng.choice(HOSTILE_VALUES)
        if rng.random() < 0.6:
            option = rng.choice(PLAN_OPTIONS)
            args = ["plan", "scene.json", "-q", "-o", "out.plan", option, value]
        else:
            option = rng.choice(LINK_OPTIONS)
            args = ["upload", "m.plan", "--connect", "udpout:127.0.0.1:9", option, value]
        (runner.folder / "out.plan").unlink(missing_ok=True)
        runner.run(args, {0, 2, 3, 4, 6}, f"option case {case}: {option} {value[:40]!r}")
    for url in HOSTILE_URLS:
        runner.run(["upload", "m.plan", "--connect", url, "--timeout", "1"], {2, 6},
                   f"upload --connect {url[:60]!r}")
        runner.run(["download", "--connect", url, "-o", "got.plan", "--timeout", "1"], {2, 6},
                   f"download --connect {url[:60]!r}")
    (runner.folder / "adir.json").mkdir()
    (runner.folder / "afile").write_text("x")
    bad_outputs = [["-o", "nope/out.json"], ["-o", "adir.json"], ["-o", "afile/out.plan"],
                   ["-o", "n" * 300 + ".json"], ["-o", "out.xyz"], ["-o", ""],
                   ["--plot", "fig.xyz"], ["--plot", "nope/fig.png"], ["--plot", "adir.json"],
                   ["-o", "out.json", "--speed", "3"], ["-o", "out.json", "--geofence"],
                   ["-o", "out.waypoints", "--geofence"]]
    for extra in bad_outputs:
        runner.run(["plan", "scene.json", "-q", *extra], {2}, f"plan {extra}")
    for bad_input in ["adir.json", "afile", "missing.json", "/dev/null", "/dev/zero", "/sys"]:
        runner.run(["plan", bad_input], {2}, f"plan input {bad_input}")
        runner.run(["check", bad_input, "scene.json"], {2}, f"check input {bad_input}")
        runner.run(["check", "m.plan", bad_input], {2}, f"check scenario {bad_input}")
        runner.run(["upload", "m.plan", "--connect", "udpout:127.0.0.1:9", "--signing-key",
                    bad_input], {2}, f"upload --signing-key {bad_input}")
    assert runner.count >= OPTION_CASES + 2 * len(HOSTILE_URLS) + len(bad_outputs) + 24


def _refuse_link(mission, url, **options):
    raise LinkTimeoutError("no vehicle (fuzz stub)")


# -- a few real processes: the real link, the real warning filters --------------------

PROCESS_CASES = [
    # (args, allowed exit codes); files are created in the case's folder
    (["plan", "scene.json", "-q", "-o", "out.json", "--seed", "-1"], {2}),
    (["plan", "huge.json", "-q", "-o", "out.json"], {2}),
    (["check", "nan-home.plan", "scene.json"], {2}),
    (["upload", "nan-home.plan", "--connect", "udpout:127.0.0.1:9", "--timeout", "1"], {2}),
    (["upload", "good.plan", "--connect", "udpout:127.0.0.1:9", "--timeout", "1"], {6}),
    (["download", "--connect", "udpout:" + "h" * 100_000 + ":9", "-o", "x.plan"], {2}),
    (["upload", "good.plan", "--connect", "udpout:127.0.0.1:9", "--timeout", "nan"], {2}),
]


@pytest.mark.parametrize(("args", "allowed"), PROCESS_CASES,
                         ids=[f"{i}-{a[0]}" for i, (a, _) in enumerate(PROCESS_CASES)])
def test_fuzz_classes_in_a_real_process(args, allowed, tmp_path):
    (tmp_path / "scene.json").write_text(json.dumps(BASE_SCENE))
    (tmp_path / "huge.json").write_text(_set_raw(BASE_SCENE, ("start", 0), "9" * 5000))
    plan = json.loads((MISSIONS / "irchel-park.plan").read_text())
    (tmp_path / "good.plan").write_text(json.dumps(plan))
    (tmp_path / "nan-home.plan").write_text(
        _set_raw(plan, ("mission", "plannedHomePosition", 2), "NaN"))
    before = _snapshot(tmp_path)
    began = time.monotonic()
    done = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "uavplan",
                           *args], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert done.returncode in allowed, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uavplan: error: "), done.stderr
    assert _snapshot(tmp_path) == before
    if "--timeout" in args and args[args.index("--timeout") + 1] == "1":
        assert time.monotonic() - began < 20
