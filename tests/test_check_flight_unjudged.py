"""``check-flight`` must not pass a log it did not really judge (issue 15, item 8).

Each log is written by ``tests/flightlog_writers.py`` over conftest's scene (a
sphere r 12 m at (50, 50, 15) in a 100 x 100 x 40 m box), in all three formats.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import scene
from flightlog_writers import fly, write_dataflash, write_tlog, write_ulog

from uavplan.cli import main
from uavplan.world.scenario import Origin

ORIGIN = Origin(47.397742, 8.545594, 488.0)
WRITERS = {".tlog": write_tlog, ".bin": write_dataflash, ".ulg": write_ulog}
THROUGH = [[5, 5, 0], [5, 5, 10], [95, 90, 20], [95, 90, 0]]  # through the sphere
AROUND = [[5, 5, 0], [5, 5, 10], [5, 90, 10], [95, 90, 10], [95, 90, 0]]  # clear of it


def run(*args) -> object:
    return CliRunner().invoke(main, ["check-flight", *map(str, args)])


def scenario_file(tmp_path: Path) -> Path:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene()))
    return path


@pytest.mark.parametrize("suffix", WRITERS)
def test_amsl_judges_a_flight_whose_relative_altitude_stays_0(tmp_path, suffix):
    """relative_alt 0 throughout (a bad home), AMSL through the sphere: judged, exit 4."""
    flight = fly(np.array(THROUGH, float), ORIGIN)
    flight[:, 4] = 0.0
    log = tmp_path / f"flat{suffix}"
    WRITERS[suffix](log, flight)
    result = run(log, scenario_file(tmp_path))
    assert result.exit_code == 4, result.output
    assert "track enters nfz[0]" in result.stderr
    assert "nothing was flown" not in result.stdout


@pytest.mark.parametrize("suffix", WRITERS)
def test_a_log_that_ends_in_the_air_is_not_passed(tmp_path, suffix):
    """Cut where the vehicle is 33 m up (the 10 m -> 36 m climb, clear of the sphere)."""
    flight = fly(np.array([[5, 5, 0], [5, 5, 10], [5, 90, 10], [5, 90, 36], [95, 90, 36],
                           [95, 90, 0]], float), ORIGIN)
    cut = int(np.argmax(flight[:, 4] > 32.9))  # the sample 33.0 m up
    log = tmp_path / f"cut{suffix}"
    WRITERS[suffix](log, flight[:cut + 1])
    result = run(log, scenario_file(tmp_path))
    assert result.exit_code == 4, result.output
    assert "the log ends 33.0 m above" in result.stderr
    assert "not landed" in result.stderr
    whole = tmp_path / f"whole{suffix}"
    WRITERS[suffix](whole, flight)
    assert run(whole, scenario_file(tmp_path)).exit_code == 0


@pytest.mark.parametrize("suffix", WRITERS)
@pytest.mark.parametrize("lat", [2147483647e-7, 0.0])
def test_one_sample_far_away_is_a_glitch_not_an_excursion(tmp_path, suffix, lat):
    flight = fly(np.array(AROUND, float), ORIGIN)
    k = 400  # mid-flight, 10 m up
    t = flight[k, 0]
    flight[k, 1] = lat
    log = tmp_path / f"glitch{suffix}"
    WRITERS[suffix](log, flight)
    result = run(log, scenario_file(tmp_path))
    assert result.exit_code == 0, result.output
    assert "bounds: inside throughout" in result.stdout
    (line,) = [x for x in result.stdout.splitlines() if x.startswith("glitch")]
    assert f"t={t:.1f} s" in line
