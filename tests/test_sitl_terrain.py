"""ArduPilot SITL flies a terrain mission over the real Zurich terrain database
(../shared/dem/N47E008.DAT in its ``terrain/`` folder, where AP_Terrain and the simulated
ground read it): relative-to-home altitudes, home on the DEM ground, up the slope of the
Zürichberg; ``check-flight --terrain`` confirms the flown track kept min_agl. Select with
``-m sitl``.

Not flown here: the ``MAV_FRAME_GLOBAL_TERRAIN_ALT`` export. For a terrain-frame mission
AP_Terrain will not arm until it holds the blocks around the vehicle too, and the .DAT
holds only 2 (it asks a ground station for the rest over TERRAIN_REQUEST)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import sitl
from conftest import require_shared
from upload_support import uavplan

from uavplan.mission.formats import read_mission

pytestmark = pytest.mark.sitl
DAT = (Path(__file__).resolve().parents[1] / ".." / "shared" / "dem" / "N47E008.DAT").resolve()
MIN_AGL = 30.0


@pytest.fixture(autouse=True)
def _shared_parts():
    """ArduPilot SITL and the .DAT from ../shared (missing: skipped, failed under CI=true)."""
    require_shared(*sitl.BUILDS, DAT)


def test_ardupilot_flies_a_terrain_mission_and_check_flight_confirms_min_agl(tmp_path):
    """Up the Zürichberg's slope (450 m, 535 -> 602 m AMSL), inside the .DAT's blocks."""
    data = {"name": "up", "origin": {"lat": 47.400, "lon": 8.557, "alt": 500.0},
            "bounds": {"min": [0, -700, -100], "max": [400, 300, 300]},
            "start": [200, 100, 10], "goal": [200, -350, 10], "clearance": 1.0,
            "terrain": {"files": [str(DAT)], "min_agl": MIN_AGL, "max_agl": 90}}
    scenario = tmp_path / "up.json"
    scenario.write_text(json.dumps(data))
    mission = tmp_path / "up.plan"
    run = uavplan("plan", str(scenario), "-q", "-o", str(mission), "--speed", "12")
    assert run.code == 0, run.stderr
    home = read_mission(mission).home
    with sitl.start_ardupilot(tmp_path, (home.lat, home.lon, home.alt),
                              terrain=(DAT,)) as vehicle:
        run = uavplan("upload", str(mission), "--connect", vehicle.url, "--timeout", "30")
        assert run.code == 0, run.stderr
        flight = sitl.fly_mission(vehicle, tmp_path / "up.tlog", timeout=120)
    assert flight.landed, f"no landing within the time limit ({flight.seconds:.0f} s)"
    run = uavplan("check-flight", str(flight.tlog), str(scenario), "--mission", str(mission))
    assert run.code == 0, run.stdout + run.stderr
    line = next(x for x in run.stdout.splitlines() if x.startswith("terrain: min AGL"))
    assert float(line.split()[3]) >= MIN_AGL - 1.0  # the track, not the legs: 1 m to stray
