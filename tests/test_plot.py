"""`uavplan plan --plot` draws a PNG of the plan."""

from __future__ import annotations

from click.testing import CliRunner
from conftest import scene

from uavplan.cli import main


def test_plot_writes_a_png(write_scene, tmp_path):
    png = tmp_path / "plan.png"
    result = CliRunner().invoke(main, ["plan", str(write_scene(scene())), "-q", "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000


def test_planar_plot_and_no_plot_when_infeasible(write_scene, tmp_path):
    wall = [{"center": [x, 50, 15], "radius": 8} for x in range(0, 101, 10)]
    path = write_scene(scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
                             start=[50, 10, 15], goal=[50, 90, 15], nfz=wall))
    png = tmp_path / "wall.png"
    result = CliRunner().invoke(main, ["plan", str(path), "-q", "--plot", str(png)])
    assert result.exit_code == 3
    assert not png.exists()
