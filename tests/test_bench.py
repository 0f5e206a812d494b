"""Smoke test of `uavplan bench`: one tiny paper case, two seeds, a few iterations."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from uavplan.bench import peers
from uavplan.cli import main

CASES = Path(__file__).resolve().parents[1] / "missions" / "paper"


@pytest.fixture
def missions(tmp_path: Path) -> Path:
    folder = tmp_path / "missions"
    folder.mkdir()
    for name in ("case01.json", "case01-3d.json"):
        shutil.copy(CASES / name, folder / name)
    return folder


def _bench(missions: Path, out: Path, *extra: str, jobs: int = 1):
    args = ["bench", "--missions", str(missions), "--out", str(out), "--cases", "1",
            "--seeds", "2", "--particles", "20", "--iterations", "8", "--jobs", str(jobs), *extra]
    return CliRunner().invoke(main, args)


def test_bench_writes_report_figures_and_sane_numbers(missions, tmp_path):
    out = tmp_path / "report"
    result = _bench(missions, out, jobs=2)  # through the process pool
    assert result.exit_code == 0, result.output
    report = (out / "report.md").read_text()
    for heading in ("Table 2 analogue", "Table 3 analogue", "Feasibility rate", "Findings"):
        assert heading in report
    assert "case01-3d" in report
    for figure in ("fig1-path-2d", "fig2-convergence", "fig3-diversity", "fig4-time",
                   "fig5-path-3d"):
        assert (out / f"{figure}.png").stat().st_size > 1000
        assert f"({figure}.png)" in report
    rows = list(csv.DictReader((out / "runs.csv").open()))
    assert len(rows) == 2 * 3 * 2  # dims x algorithms x seeds
    assert {r["algorithm"] for r in rows} == {"cpso", "wpso", "npso"}
    for row in rows:
        assert float(row["cost"]) >= float(row["straight"]) - 1e-6
        assert float(row["length"]) >= float(row["straight"]) - 1e-6
        assert float(row["wall_time"]) > 0
        assert float(row["final_diversity"]) >= 0
        assert row["iterations"] == "8" and row["particles"] == "20"


def test_bench_resumes_from_its_cache(missions, tmp_path):
    assert _bench(missions, tmp_path / "a", "--dims", "2d").exit_code == 0
    assert len(list((missions / ".cache").glob("case01-*.json"))) == 6
    again = _bench(missions, tmp_path / "b", "--dims", "2d")
    assert again.exit_code == 0
    assert "6 runs (6 from cache)" in (tmp_path / "b" / "report.md").read_text()


def test_missing_peers_are_named(missions, tmp_path, monkeypatch):
    reason = "pyswarms is not installed; pip install '.[bench]'"
    monkeypatch.setattr(peers, "missing_peers", lambda: {name: reason for name in peers.PEERS})
    result = _bench(missions, tmp_path / "r", "--dims", "2d", "--peers", "--no-figures")
    assert result.exit_code == 0, result.output
    assert "pyswarms-gbest skipped" in result.stderr
    assert "OMPL BIT* not run" in (tmp_path / "r" / "report.md").read_text()


def test_unknown_cases_exit_2(missions, tmp_path):
    result = _bench(missions, tmp_path / "r", "--dims", "2d", "--cases", "x")
    assert result.exit_code == 2
    assert "--cases" in result.stderr


def test_bench_auto_row_reports_the_gap_to_the_exact_optimum(missions, tmp_path):
    out = tmp_path / "r"
    result = _bench(missions, out, "--auto", "--no-figures")
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((out / "runs.csv").open()))
    auto = [r for r in rows if r["algorithm"] == "auto"]
    assert len(rows) == 2 * 4 * 2 and len(auto) == 4
    for row in rows:
        if row["dims"] == "2d":  # every planar run is at least the exact optimum
            assert float(row["length"]) >= float(row["optimum"]) - 1e-9
    planar = [r for r in auto if r["dims"] == "2d"]
    assert all(float(r["length"]) <= 1.01 * float(r["optimum"]) for r in planar)
    report = (out / "report.md").read_text()
    assert "Default pipeline (auto): optimality gap (planar" in report
    assert "| case01 | 26.367 |" in report


def test_bench_runs_on_a_dask_cluster_with_the_same_cache(missions, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        result = _bench(missions, tmp_path / "a", "--dims", "2d", "--no-figures",
                        "--scheduler", cluster.scheduler_address)
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((tmp_path / "a" / "runs.csv").open()))
    assert len(rows) == 6 and {r["algorithm"] for r in rows} == {"cpso", "wpso", "npso"}
    again = _bench(missions, tmp_path / "b", "--dims", "2d", "--no-figures")  # local, cached
    assert again.exit_code == 0
    assert "6 runs (6 from cache)" in (tmp_path / "b" / "report.md").read_text()
    assert [r["cost"] for r in csv.DictReader((tmp_path / "b" / "runs.csv").open())] == \
        [r["cost"] for r in rows]


def test_bench_unreachable_scheduler_exits_2(missions, tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    from uavplan.cli import bench

    monkeypatch.setattr(bench, "SCHEDULER_TIMEOUT", 0.5)
    result = _bench(missions, tmp_path / "r", "--dims", "2d", "--scheduler",
                    "tcp://127.0.0.1:9")
    assert result.exit_code == 2
    assert "cannot reach the Dask scheduler" in result.stderr
