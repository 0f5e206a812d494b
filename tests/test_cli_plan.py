"""`uavplan plan` as a user runs it: outputs, summary, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from click.testing import CliRunner
from conftest import scene, walled_scene
from scenes import random_scene

from uavplan.cli import main
from uavplan.planning.cost import segment_squared_distances
from uavplan.planning.swarm import DEFAULT_HANDLES


def test_plan_writes_local_path_json(write_scene, tmp_path):
    out = tmp_path / "path.json"
    result = CliRunner().invoke(main, ["plan", str(write_scene(scene())), "-o", str(out)])
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["frame"] == "local-enu"
    assert doc["points"][0] == [5, 5, 10]
    assert doc["points"][-1] == [95, 90, 20]
    assert doc["feasible"] is True
    assert doc["algorithm"] == "auto"  # the default pipeline; -a npso: tests/test_auto.py
    assert "auto: cost" in result.stdout and "feasible" in result.stdout


def test_quiet_prints_nothing(write_scene, tmp_path):
    out = tmp_path / "path.json"
    result = CliRunner().invoke(main, ["plan", str(write_scene(scene())), "-q", "-o", str(out)])
    assert result.exit_code == 0
    assert result.stdout == "" and result.stderr == ""
    assert out.exists()


def test_options_override_the_scenario(write_scene, tmp_path):
    out = tmp_path / "path.json"
    args = ["plan", str(write_scene(scene(nfz=[]))), "-a", "cpso", "--particles", "7",
            "--iterations", "5", "--seed", "4", "--handles", "5", "--samples", "33", "-q",
            "-o", str(out)]
    assert CliRunner().invoke(main, args).exit_code == 0
    doc = json.loads(out.read_text())
    assert (doc["algorithm"], doc["particles"], doc["iterations"], doc["seed"]) == (
        "cpso", 7, 5, 4)
    assert DEFAULT_HANDLES != 5 and (doc["handle_count"], len(doc["handles"])) == (5, 5)
    assert doc["sample_count"] == 33 and len(doc["history"]["best_cost"]) == 5


def test_no_feasible_path_exits_3_and_writes_nothing(write_scene, tmp_path):
    path = write_scene(walled_scene())
    out = tmp_path / "path.json"
    result = CliRunner().invoke(main, ["plan", str(path), "-q", "-o", str(out)])
    assert result.exit_code == 3
    assert len(result.stderr.strip().splitlines()) == 1
    assert "no feasible path" in result.stderr
    assert not out.exists()


def test_a_swarms_exit_3_states_what_feasible_needs(write_scene, tmp_path):
    """Feasible means clearance + the exporter's 2 cm (+ the track margin for missions)."""
    data = walled_scene()
    data["planner"].update(algorithm="npso", iterations=5)
    path = write_scene(data)
    plain = CliRunner().invoke(main, ["plan", str(path), "-q"])
    mission = CliRunner().invoke(main, ["plan", str(path), "-q", "-o", str(tmp_path / "m.plan")])
    assert plain.exit_code == mission.exit_code == 3
    assert "1.02 m required (1 m clearance + 0.02 m rounding margin)" in plain.stderr
    assert ("2.52 m required (1 m clearance + 1.5 m track margin + 0.02 m rounding margin)"
            in mission.stderr)


def test_unseen_dense_scene_in_a_child_process(tmp_path):
    """400 m x 400 m x 80 m with 45 NFZ: the written samples clear every NFZ."""
    data = random_scene(seed=11)
    src = tmp_path / "dense.json"
    src.write_text(json.dumps(data))
    out = tmp_path / "out.json"
    proc = subprocess.run(
        [sys.executable, "-m", "uavplan", "plan", str(src), "-a", "npso", "--seed", "1",
         "-o", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip() == f"wrote {out}"  # no progress bar when not a TTY
    points = np.array(json.loads(out.read_text())["points"])
    centers = np.array([z["center"] for z in data["nfz"]])
    radii = np.array([z["radius"] for z in data["nfz"]])
    gaps = np.linalg.norm(points[:, None] - centers[None], axis=2) - radii
    assert gaps.min() >= data["clearance"]
    legs = np.sqrt(segment_squared_distances(points[:-1], points[1:], centers)) - radii
    assert legs.min() >= data["clearance"] - 0.01
    assert np.all(points >= 0) and np.all(points <= [400, 400, 80])


def test_mission_options_without_a_mission_output_exit_2(write_scene, tmp_path):
    out = tmp_path / "path.json"
    result = CliRunner().invoke(main, ["plan", str(write_scene(scene())), "--speed", "5",
                                       "-o", str(out)])
    assert result.exit_code == 2
    assert "--speed" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()
