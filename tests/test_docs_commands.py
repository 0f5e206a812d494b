"""Every command the README and docs/*.md show in a fenced ``sh`` block runs (issue 16).

Each ``uavplan ...`` line runs, in order, in a temp directory holding a
copy of the repository's ``missions/`` and ``tests/flightlogs/``; it must exit with the code
its trailing ``# exit N`` states, else 0, without a traceback. An HTML comment on the line
before a block says how it runs:

- ``<!-- not run: REASON -->`` — not run (the reason is the doc's own; kept few);
- ``<!-- sitl: ardupilot ... -->`` — against a real ArduPilot SITL from ``../shared``
  (tests/sitl.py), its URL and log directory put in place of the doc's;
- ``<!-- stand-in vehicle: tests/sim_vehicle.py -->`` — against MAVSDK's MissionRawServer.

Synopses (``uavplan plan SCENARIO [-a ...]``) are ``text`` blocks; ``python`` blocks run
too. The README's quick start is run by ``.ci/run``: the test asserts that it holds those
lines verbatim.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import sitl
from click.testing import CliRunner
from conftest import require_shared
from sim_vehicle import SimVehicle

from uavplan.cli import main

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")
MARKER = re.compile(r"<!--\s*(.*?)\s*-->")
SITL_URL = "tcp:127.0.0.1:5760"  # what the README's tour connects to
SITL_LOGS = "sitl/logs/"  # where the tour's SITL writes its DataFlash logs
STAND_IN_URL = "udpout:127.0.0.1:14550"


@dataclass
class Block:
    doc: Path
    line: int  # of the opening fence, 1-based
    marker: str  # the HTML comment before it, "" when none
    commands: list[str]  # continued lines joined

    def __str__(self) -> str:
        return f"{self.doc.relative_to(ROOT)}:{self.line}"


def blocks(doc: Path, lang: str = "sh") -> list[Block]:
    """The ``lang`` blocks of ``doc`` with the marker before each."""
    found, lines = [], doc.read_text().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].strip() == f"```{lang}":
            before = next((x.strip() for x in reversed(lines[:i]) if x.strip()), "")
            marker = MARKER.fullmatch(before)
            start, body = i, []
            i += 1
            while lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            text = "\n".join(body)
            if lang == "sh":
                joined = text.replace("\\\n", " ")  # continued lines
                commands = [c.strip() for c in joined.splitlines() if c.strip()]
            else:
                commands = [text]
            found.append(Block(doc, start + 1, marker.group(1) if marker else "", commands))
        i += 1
    return found


ALL = [b for doc in DOCS for b in blocks(doc)]
PYTHON = [b for doc in DOCS for b in blocks(doc, "python")]
QUICK_START = ALL[0]


IN_PROCESS = ("plan", "check", "check-flight")  # pure computations: no vehicle, no pool


def _run(command: str, cwd: Path, replace: dict[str, str] | None = None) -> None:
    """Run one doc command in ``cwd``: plan, check and check-flight in this process
    (click's runner on the CLI's own entry point: no start-up cost), the others, and any
    with ``--upload``, in a child process as a user would."""
    expected = int(m.group(1)) if (m := EXIT.search(command)) else 0
    argv = shlex.split(command, comments=True)
    assert argv[0] == "uavplan", command
    for old, new in (replace or {}).items():
        argv = [a.replace(old, new) for a in argv]
    if argv[1] in IN_PROCESS and "--upload" not in argv:
        here = Path.cwd()
        os.chdir(cwd)
        try:
            result = CliRunner().invoke(main, argv[1:])
        finally:
            os.chdir(here)
        code, stderr = result.exit_code, result.stderr
        assert not isinstance(result.exception, Exception) or code == expected, (
            f"{command}: {result.exception!r}")
    else:
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        done = subprocess.run([sys.executable, "-m", "uavplan", *argv[1:]], cwd=cwd, env=env,
                              capture_output=True, text=True, timeout=300)
        code, stderr = done.returncode, done.stderr
    assert "Traceback" not in stderr, f"{command}\n{stderr}"
    assert code == expected, f"{command}: exit {code}, the doc says {expected}\n{stderr}"


def _workdir(tmp_path: Path) -> Path:
    """A copy of missions/ and tests/flightlogs/ in tmp_path/work, with ../shared beside
    it (a link to the checkout's), as the examples' relative paths expect."""
    work = tmp_path / "work"
    shutil.copytree(ROOT / "missions", work / "missions",
                    ignore=shutil.ignore_patterns(".cache"))
    shutil.copytree(ROOT / "tests" / "flightlogs", work / "tests" / "flightlogs")
    (tmp_path / "shared").symlink_to((ROOT.parent / "shared").resolve())
    return work


def _need_sitl() -> None:
    require_shared(*sitl.BUILDS)


def test_the_docs_have_commands_and_every_block_is_run_or_says_why():
    assert QUICK_START.doc.name == "README.md" and len(ALL) > 10
    for block in ALL[1:]:
        if block.marker.startswith("not run:"):
            assert len(block.marker) > len("not run: ") + 10, f"{block}: say why"
            continue
        assert block.marker == "" or block.marker.startswith(("sitl: ", "stand-in vehicle:")), \
            f"{block}: unknown marker {block.marker!r}"
        for command in block.commands:
            assert command.startswith("uavplan "), f"{block}: {command!r} is not run"
    not_run = [b for b in ALL if b.marker.startswith("not run:")]
    assert len(not_run) <= 4, [str(b) for b in not_run]  # exceptions stay few


def test_the_quick_start_is_what_ci_runs():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    for command in QUICK_START.commands:
        assert command in ci, f".ci/run does not run the README's {command!r}"


@pytest.mark.parametrize("doc", DOCS, ids=lambda d: d.name)
def test_every_command_of_a_doc_runs(doc, tmp_path):
    work = _workdir(tmp_path)
    ran = 0
    for block in (b for b in ALL[1:] if b.doc == doc and not b.marker):
        for command in block.commands:
            _run(command, work)
            ran += 1
    if doc.name == "README.md":
        assert ran >= 4


def test_every_python_example_runs(tmp_path):
    assert PYTHON
    work = _workdir(tmp_path)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    for block in PYTHON:
        if block.marker.startswith("not run:"):
            continue
        done = subprocess.run([sys.executable, "-c", block.commands[0]], cwd=work, env=env,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, f"{block}\n{done.stderr}"


def test_the_stand_in_vehicle_commands_run(tmp_path):
    stand_in = [b for b in ALL if b.marker.startswith("stand-in vehicle:")]
    assert stand_in
    work = _workdir(tmp_path)
    with SimVehicle() as vehicle:
        for block in stand_in:
            for command in block.commands:
                _run(command, work, {STAND_IN_URL: vehicle.url})


@pytest.mark.sitl
def test_the_tours_upload_and_check_flight_run_on_a_real_sitl(tmp_path):
    """The README's steps 4-5: the upload and download against ArduPilot SITL started at
    the scenario's origin, a flight in AUTO (what the doc's ground station does), and
    check-flight of the DataFlash log the SITL wrote."""
    _need_sitl()
    readme = [b for b in ALL if b.doc.name == "README.md"]
    upload = [b for b in readme if b.marker == "sitl: ardupilot"]
    flight = [b for b in readme if b.marker == "sitl: ardupilot, after a flight"]
    assert upload and flight
    start = next(b for b in readme if "arducopter" in " ".join(b.commands))
    lat, lon, alt, _ = (float(v) for v in re.search(r"--home (\S+)", " ".join(start.commands))
                        .group(1).split(","))
    work = _workdir(tmp_path)
    plan = next(c for b in readme[1:] for c in b.commands if "-o irchel-park.plan" in c)
    _run(plan, work)  # the tour's step 1
    home = json.loads((work / "irchel-park.plan").read_text())["mission"]["plannedHomePosition"]
    assert [lat, lon, alt] == pytest.approx(home, abs=1e-7), "the SITL starts at the planned home"
    with sitl.start_ardupilot(tmp_path, home=(lat, lon, alt)) as vehicle:
        for block in upload:
            for command in block.commands:
                _run(command, work, {SITL_URL: vehicle.url})
        flown = sitl.fly_mission(vehicle, tmp_path / "flight.tlog", timeout=300)
        assert flown.landed
    logs = f"{vehicle.workdir / 'logs'}/"
    assert (vehicle.workdir / "logs" / "00000001.BIN").is_file()
    for block in flight:
        for command in block.commands:
            _run(command, work, {SITL_LOGS: logs})


def test_every_relative_link_of_the_docs_names_a_file():
    for doc in DOCS:
        for target in re.findall(r"\]\(([^)\s]+)\)", doc.read_text()):
            if "://" in target:
                continue
            path = target.split("#")[0]
            assert not path or (doc.parent / path).exists(), f"{doc.name}: {target}"
