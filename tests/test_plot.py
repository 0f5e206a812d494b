"""`uavplan plan --plot` draws a PNG of the plan."""

from __future__ import annotations

from click.testing import CliRunner
from conftest import scene, walled_scene

from uavplan.cli import main


def test_plot_writes_a_png(write_scene, tmp_path):
    png = tmp_path / "plan.png"
    result = CliRunner().invoke(main, ["plan", str(write_scene(scene())), "-q", "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000


def test_planar_plot_and_no_plot_when_infeasible(write_scene, tmp_path):
    path = write_scene(walled_scene())
    png = tmp_path / "wall.png"
    result = CliRunner().invoke(main, ["plan", str(path), "-q", "--plot", str(png)])
    assert result.exit_code == 3
    assert not png.exists()
