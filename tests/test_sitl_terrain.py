"""ArduPilot SITL flies terrain missions up the slope of the Zürichberg, and
``check-flight`` confirms the flown track kept min_agl. Select with ``-m sitl``.

* Relative-to-home altitudes, home on the DEM ground, over the real Zurich terrain
  database (../shared/dem/N47E008.DAT in its ``terrain/`` folder, where AP_Terrain and
  the simulated ground read it).
* ``MAV_FRAME_GLOBAL_TERRAIN_ALT`` (``plan --altitude-frame terrain``) with no terrain
  file on the vehicle: AP_Terrain will not arm a terrain-frame mission before it holds
  the blocks around it and the mission's, so ``upload --terrain`` serves them from the
  SRTM tile (TERRAIN_REQUEST -> TERRAIN_DATA) until its TERRAIN_REPORTs show the
  mission's ground, and the harness goes on serving in flight; the simulated ground is
  that served terrain.
* Beside an SRTM void: what the DEM does not know is never served nor claimed held."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import sitl
from conftest import require_shared
from upload_support import uavplan

from uavplan.link.terrain_serve import dem_ground
from uavplan.mission.formats import read_mission
from uavplan.mission.item import MAV_FRAME_GLOBAL_TERRAIN_ALT_INT

pytestmark = pytest.mark.sitl
DEM = (Path(__file__).resolve().parents[1] / ".." / "shared" / "dem").resolve()
DAT, HGT = DEM / "N47E008.DAT", DEM / "N47E008.hgt"
MIN_AGL = 30.0
MAX_AGL_DOWN = 150.0  # m: room for the legs at 10 m/s down the slope


@pytest.fixture(autouse=True)
def _shared_parts():
    """ArduPilot SITL and the DEMs from ../shared (missing: skipped, failed under CI=true)."""
    require_shared(*sitl.BUILDS, DAT, HGT)


def _up_the_slope(files: list[str], min_agl: float = MIN_AGL, max_agl: float = 100.0) -> dict:
    """Up the Zürichberg's slope (450 m, 535 -> 602 m AMSL), inside the .DAT's blocks
    (the start's cells span 506..541 m: 90 m leaves the legs no room above once the band
    is narrowed by the track margin)."""
    return {"name": "up", "origin": {"lat": 47.400, "lon": 8.557, "alt": 500.0},
            "bounds": {"min": [0, -700, -100], "max": [400, 300, 300]},
            "start": [200, 100, 10], "goal": [200, -350, 10], "clearance": 1.0,
            "terrain": {"files": files, "min_agl": min_agl, "max_agl": max_agl}}


def _min_agl(run) -> float:
    line = next(x for x in run.stdout.splitlines() if x.startswith("terrain: min AGL"))
    return float(line.split()[3])


def test_ardupilot_flies_a_terrain_mission_and_check_flight_confirms_min_agl(tmp_path):
    """Relative-to-home altitudes over the .DAT."""
    scenario = tmp_path / "up.json"
    scenario.write_text(json.dumps(_up_the_slope([str(DAT)])))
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
    assert _min_agl(run) >= MIN_AGL  # the legs keep min_agl + the 1.5 m track margin


def test_ardupilot_flies_a_terrain_frame_mission_on_terrain_uavplan_serves(tmp_path):
    """MAV_FRAME_GLOBAL_TERRAIN_ALT waypoints; every block of the vehicle's terrain comes
    from ``upload --terrain N47E008.hgt`` (TERRAIN_SPACING 30 m: at the default 100 m
    the vehicle's bilinear ground departs from the DEM's by up to 2.9 m on this track,
    at 30 m by 0.5 m). Planned at 5 m/s from the scenario the flight is judged against:
    the legs keep the band narrowed by the track margin and by the lag Copter's terrain
    following shows at that speed on this slope (uavplan.mission.terrain_follow)."""
    scenario = tmp_path / "up.json"
    scenario.write_text(json.dumps(_up_the_slope([str(HGT)])))
    mission = tmp_path / "up.plan"
    run = uavplan("plan", str(scenario), "-o", str(mission), "--speed", "5",
                  "--altitude-frame", "terrain")
    assert run.code == 0, run.stderr
    assert "terrain-following lag at 5 m/s" in run.stderr
    loaded = read_mission(mission)
    frames = {item.frame for item in loaded.items if item.command == 16}  # NAV_WAYPOINT
    assert frames == {MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}
    run = _fly_on_served_terrain(tmp_path, mission, scenario)
    assert run.code == 0, run.stdout + run.stderr
    assert _min_agl(run) >= MIN_AGL


def _fly_on_served_terrain(tmp_path: Path, mission: Path, scenario: Path):
    """``mission`` uploaded with ``upload --terrain`` serving the SRTM tile (TERRAIN_SPACING
    30), flown on that terrain, and judged: ``check-flight``'s run on the log."""
    loaded = read_mission(mission)
    home = loaded.home
    with sitl.start_ardupilot(tmp_path, (home.lat, home.lon, home.alt),
                              params={"TERRAIN_SPACING": 30}) as vehicle:
        run = uavplan("upload", str(mission), "--connect", vehicle.url, "--timeout", "60",
                      "--terrain", str(HGT))
        assert run.code == 0, run.stdout + run.stderr
        assert "terrain: the vehicle holds the ground at all" in run.stdout, run.stdout
        flight = sitl.fly_mission(vehicle, tmp_path / f"{mission.stem}.tlog", timeout=240,
                                  terrain=dem_ground([HGT], loaded))
    assert flight.landed, f"no landing within the time limit ({flight.seconds:.0f} s)"
    return uavplan("check-flight", str(flight.tlog), str(scenario), "--mission", str(mission))


def _max_agl(run) -> float:
    line = next(x for x in run.stdout.splitlines() if x.startswith("terrain: min AGL"))
    return float(line.split("max AGL ")[1].split()[0])


def test_ardupilot_follows_terrain_down_the_slope_inside_the_band(tmp_path):
    """The same slope flown down in ``MAV_FRAME_GLOBAL_TERRAIN_ALT`` at Copter's default
    speed (10 m/s): the ground falls away (2.4 m/s) faster than ``WPNAV_SPEED_DN`` (1.5
    m/s) lets Copter descend, so it trails above its terrain target; the legs keep the
    band narrowed for that, and check-flight finds the flown track inside the plain band."""
    data = _up_the_slope([str(HGT)], max_agl=MAX_AGL_DOWN)
    data["start"], data["goal"] = data["goal"], data["start"]
    scenario = tmp_path / "down.json"
    scenario.write_text(json.dumps(data))
    mission = tmp_path / "down.plan"
    run = uavplan("plan", str(scenario), "-o", str(mission), "--altitude-frame", "terrain")
    assert run.code == 0, run.stderr
    run = _fly_on_served_terrain(tmp_path, mission, scenario)
    assert run.code == 0, run.stdout + run.stderr
    assert _min_agl(run) >= MIN_AGL and _max_agl(run) <= MAX_AGL_DOWN
    assert "track margin" not in run.stdout  # 7.4 m above its legs, 0.4 m beside them


def test_terrain_the_dem_does_not_know_is_never_claimed_held(tmp_path):
    """Home 950 m east of an SRTM void (47.4342 N 8.4975 E): the mission's own ground is
    known, but the vehicle's block holds the void, so it asks for those sub-grids again
    and again (and for nothing else first). ``upload --terrain`` serves the rest, never
    those, and is exit 6 at --timeout naming them."""
    scenario = tmp_path / "void.json"
    scenario.write_text(json.dumps({
        "name": "void", "origin": {"lat": 47.4342, "lon": 8.5100, "alt": 450.0},
        "bounds": {"min": [-100, -100, -100], "max": [100, 200, 300]},
        "start": [0, 0, 10], "goal": [0, 100, 10], "clearance": 1.0,
        "terrain": {"files": [str(HGT)], "min_agl": 20, "max_agl": 120}}))
    mission = tmp_path / "void.plan"
    run = uavplan("plan", str(scenario), "-q", "-o", str(mission))
    assert run.code == 0, run.stderr
    home = read_mission(mission).home
    with sitl.start_ardupilot(tmp_path, (home.lat, home.lon, home.alt)) as vehicle:
        run = uavplan("upload", str(mission), "--connect", vehicle.url, "--timeout", "20",
                      "--terrain", str(HGT))
    assert run.code == 6, run.stdout + run.stderr
    assert "uploaded and verified" in run.stdout
    assert "terrain: not held by the vehicle after" in run.stderr
    assert "the DEM does not know the ground of 2 requested 4x4 grids (first at 47.43" \
        in run.stderr
    assert "holds the ground" not in run.stdout
