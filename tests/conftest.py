"""Shared fixtures: small scenario dicts and files; the ../shared data tests need."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from mavsdk.component_type import ComponentType
from mavsdk.mavsdk import Configuration, Mavsdk
from mavsdk.plugins.mission_raw.mission_raw import MissionRaw

# One pymavlink state for the whole run, the one uavplan.link sets: MAVLink 2, the common
# dialect. A module that set MAVLINK20 after mavutil was imported without it (tests/sitl.py
# after tests/independent.py's mavwp) left mavutil's v1 classes taking v2 arguments.
os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

mavutil.set_dialect("common")

SHARED = Path(__file__).resolve().parents[1].parent / "shared"  # ../shared from the repo root


def require_shared(*parts: Path) -> None:
    """Skip the calling test when a part of ``../shared`` it needs is missing, and fail
    it instead under ``CI=true``: a CI run must never pass having flown or read nothing."""
    missing = [str(part) for part in parts if not part.exists()]
    if not missing:
        return
    why = f"not in ../shared: {', '.join(missing)}"
    if os.environ.get("CI") == "true":
        pytest.fail(f"{why} (CI=true: a missing ../shared part fails)", pytrace=False)
    pytest.skip(why)


AUTOPILOT = {"ardupilot": mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, "px4": mavlink.MAV_AUTOPILOT_PX4}


def scene(**changes) -> dict:
    """A small valid 3D scenario dict; ``changes`` replace top-level keys."""
    data = {
        "name": "unit",
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [0, 0, 0], "max": [100, 100, 40]},
        "start": [5, 5, 10],
        "goal": [95, 90, 20],
        "nfz": [{"center": [50, 50, 15], "radius": 12}],
        "clearance": 1.0,
        "planner": {"particles": 30, "iterations": 40},
    }
    data.update(changes)
    return data


def walled_scene() -> dict:
    """A planar scene whose goal a wall of overlapping zones cuts off: no feasible path."""
    wall = [{"center": [x, 50, 15], "radius": 8} for x in range(0, 101, 10)]
    return scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
                 start=[50, 10, 15], goal=[50, 90, 15], nfz=wall)


@pytest.fixture
def write_scene(tmp_path: Path):
    """Write a scenario (dict or raw text) to a file and return its path."""

    def write(content, name: str = "scene.json") -> Path:
        path = tmp_path / name
        text = content if isinstance(content, str) else json.dumps(content)
        path.write_text(text)
        return path

    return write


@pytest.fixture(scope="session")
def importers():
    """MAVSDK MissionRaw plugins bound to a raw-connection 'vehicle' of each firmware."""
    sdks, plugins = [], {}
    for firmware, autopilot in AUTOPILOT.items():
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        sdk.add_any_connection("raw://")
        encoder = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        heartbeat = encoder.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, autopilot, 0, 0,
                                             mavlink.MAV_STATE_STANDBY)
        sdk.pass_received_raw_bytes(heartbeat.pack(encoder))
        system = sdk.first_autopilot(5.0)
        assert system is not None
        plugins[firmware] = MissionRaw(system)
        sdks.append(sdk)
    yield plugins
    for sdk in sdks:
        sdk.destroy()


BURNER = "UAVPLAN_SITL_BURNER"  # =1: every SITL test runs beside a CPU burner
BURNER_SECONDS = 900.0  # the burner's own limit, should a test hang


@pytest.fixture(autouse=True)
def _cpu_burner(request):
    """With ``UAVPLAN_SITL_BURNER=1``, each ``sitl``-marked test runs beside a process
    spinning one core at 100 % (a busy ground station: on two cores the simulator and
    uavplan then share the other); stopped by its PID when the test ends."""
    if os.environ.get(BURNER) != "1" or request.node.get_closest_marker("sitl") is None:
        yield
        return
    import sitl

    with sitl.cpu_burner(BURNER_SECONDS):
        yield
