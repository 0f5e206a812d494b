"""Golden-file CLI tests: `uavplan check` on committed missions prints exactly the golden text.

Regenerate a golden file after an intended change of output with, e.g.:
    uavplan check missions/irchel-park.waypoints missions/irchel-park.json \
        > tests/golden/check-irchel-park-waypoints.txt
"""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from uavplan.cli import main

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"

CASES = [
    # (mission, scenario, golden stdout, exit code)
    ("missions/irchel-park.waypoints", "missions/irchel-park.json",
     "check-irchel-park-waypoints.txt", 0),
    # written by pymavlink's MAVWPLoader: a straight line through five NFZ
    ("tests/golden/straight-line.waypoints", "missions/irchel-park.json",
     "check-straight-line.txt", 4),
]


@pytest.mark.parametrize(("mission", "scenario", "golden", "code"), CASES)
def test_check_output_matches_golden(mission, scenario, golden, code, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = CliRunner().invoke(main, ["check", mission, scenario])
    assert result.exit_code == code, result.output
    assert result.stdout == (GOLDEN / golden).read_text()


def test_committed_plan_and_waypoints_agree(monkeypatch):
    """The bundled .plan and .waypoints hold the same mission: same check line."""
    monkeypatch.chdir(ROOT)
    lines = [
        CliRunner().invoke(main, ["check", f"missions/irchel-park{suffix}",
                                  "missions/irchel-park.json"]).stdout.split(":", 1)[1]
        for suffix in (".plan", ".waypoints")
    ]
    assert lines[0] == lines[1]
