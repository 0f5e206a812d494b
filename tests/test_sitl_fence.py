"""Fences the vehicle can hold, on the real autopilots in ../shared (issue 18 item 3).

`plan --geofence --upload` of a 64-zone scene, and `upload` of a 300-zone scene's
`--geofence` export (its straight path: planning 300 zones takes seconds), to ArduPilot
Copter SITL and PX4 SITL: each fence fits what the firmware holds, is uploaded,
verified, and `download` gives it back equal. A file whose fence the vehicle refuses (64 circles on
ArduPilot, 65 on PX4) is exit 5 with the vehicle's reason and a hint, and the vehicle
keeps the fence it had. One simulator per autopilot, stopped by its PID.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import sitl
from scenes import export_straight, zones_beside_line
from upload_support import fence_circles, uavplan_here

from uavplan.link.storage import differences
from uavplan.link.upload import download_mission
from uavplan.link.url import parse_url
from uavplan.mission.formats import read_mission, write_mission
from uavplan.mission.item import MAV_MISSION_TYPE_FENCE, MAV_MISSION_TYPE_MISSION

pytestmark = [
    pytest.mark.sitl,
    pytest.mark.skipif(not sitl.available(), reason="SITL builds not in ../shared"),
]
REFUSED = {"ardupilot": (64, 'vehicle: "Fence exceeds storage size"',
                         "ArduPilot Copter holds at most 70 fence items in 560 bytes,"
                         " this fence takes 64 items, 837 bytes"),
           "px4": (65, "MAV_MISSION_NO_SPACE",
                   "PX4 holds at most 64 fence items, this fence takes 65 items")}


def _held_equal(path: Path, url: str, autopilot: str) -> None:
    sent, held = read_mission(path), download_mission(parse_url(url), timeout=30)
    for mission_type, ours, theirs in [(MAV_MISSION_TYPE_MISSION, sent.items, held.items),
                                       (MAV_MISSION_TYPE_FENCE, sent.fence, held.fence)]:
        assert len(ours) == len(theirs)
        for a, b in zip(ours, theirs, strict=True):
            assert differences(a, b, autopilot, mission_type) == [], (a, b)


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_geofence_scenes_of_64_and_300_zones_upload_and_read_back_equal(tmp_path, autopilot):
    start = sitl.start_ardupilot if autopilot == "ardupilot" else sitl.start_px4
    with start(tmp_path) as vehicle:
        for count in (64, 300):
            data = zones_beside_line(count, seed=count)
            out = tmp_path / f"zones-{count}.plan"
            if count == 64:
                scenario = tmp_path / f"zones-{count}.json"
                scenario.write_text(json.dumps(data))
                run = uavplan_here("plan", str(scenario), "-o", str(out), "--geofence",
                                   "--firmware", autopilot, "--upload", vehicle.url)
                assert "fence: not exported, as" in run.stderr  # more zones than it holds
            else:
                assert any(w.startswith("fence: not exported, as")
                           for w in export_straight(data, autopilot, out))
                run = uavplan_here("upload", str(out), "--connect", vehicle.url)
            assert run.code == 0, run.stderr
            fence = read_mission(out).fence
            assert f"uploaded and verified {len(read_mission(out).items)} mission," \
                   f" {len(fence)} fence" in run.stdout
            _held_equal(out, vehicle.url, autopilot)
        # a file whose fence the vehicle cannot hold: exit 5, its reason and a hint
        circles, reason, hint = REFUSED[autopilot]
        big = tmp_path / "big.plan"
        write_mission(big, replace(read_mission(out), fence=fence_circles(circles)))
        run = uavplan_here("upload", str(big), "--connect", vehicle.url, "--timeout", "30")
        assert run.code == 5, run.stderr
        assert reason in run.stderr and hint in run.stderr, run.stderr
        assert f"re-plan with --geofence --firmware {autopilot}" in run.stderr
        assert "the vehicle keeps its earlier fence" in run.stderr
        assert len(run.stderr.strip().splitlines()) == 1
        held = download_mission(parse_url(vehicle.url), timeout=30).fence
        assert [(i.x, i.y, i.command) for i in held] == [(i.x, i.y, i.command) for i in fence]
