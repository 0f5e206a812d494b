"""Connection URLs, autopilot conventions, verification and signing keys (no network)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink
from upload_support import HOME, waypoints

from uavplan.core.errors import InputError, VerificationError
from uavplan.link.protocol import result_name
from uavplan.link.roundtrip import CEILING, DEFAULT, FLOOR, RoundTrip
from uavplan.link.signing import read_signing_key
from uavplan.link.url import parse_url
from uavplan.link.verify import verify_items
from uavplan.link.wire import autopilot_from_heartbeat, from_wire, to_wire
from uavplan.mission.item import (
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    deg_to_e7,
    float_frame,
)


@pytest.mark.parametrize(("text", "pymavlink", "mavsdk"), [
    ("udpin:0.0.0.0:14550", "udpin:0.0.0.0:14550", "udpin://0.0.0.0:14550"),
    ("udpout:127.0.0.1:14550", "udpout:127.0.0.1:14550", "udpout://127.0.0.1:14550"),
    ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760", "tcpout://127.0.0.1:5760"),
    ("udpin://0.0.0.0:14540", "udpin:0.0.0.0:14540", "udpin://0.0.0.0:14540"),
    ("tcpout://10.0.0.2:5760", "tcp:10.0.0.2:5760", "tcpout://10.0.0.2:5760"),
    ("/dev/ttyUSB0", "/dev/ttyUSB0", "serial:///dev/ttyUSB0:921600"),
    ("serial:///dev/ttyACM0:115200", "/dev/ttyACM0", "serial:///dev/ttyACM0:115200"),
])
def test_urls_users_know(text, pymavlink, mavsdk):
    url = parse_url(text, baud=921600)
    assert url.pymavlink_device() == pymavlink
    assert url.mavsdk_url() == mavsdk


@pytest.mark.parametrize("text", [
    "udpin:0.0.0.0", "udpout:127.0.0.1:0", "udpout:127.0.0.1:70000", "tcp::5760",
    "http://127.0.0.1:80", "127.0.0.1:14550", "udpout:127.0.0.1:port", "", "udp",
])
def test_malformed_urls_are_input_errors(text):
    with pytest.raises(InputError, match="malformed connection URL"):
        parse_url(text)


def test_ardupilot_gets_one_home_at_seq0_and_loses_it_on_download():
    items = waypoints(5)
    wire = to_wire(items, "ardupilot", MAV_MISSION_TYPE_MISSION, HOME)
    assert [item.seq for item in wire] == list(range(6))
    home = wire[0]
    assert (home.frame, home.x, home.y, home.z) == (
        MAV_FRAME_GLOBAL, deg_to_e7(HOME.lat), deg_to_e7(HOME.lon), HOME.alt)
    assert all(a.same_as(replace(b, seq=a.seq, frame=float_frame(b.frame)))
               for a, b in zip(wire[1:], items, strict=True))
    back, back_home = from_wire(wire, "ardupilot", MAV_MISSION_TYPE_MISSION)
    assert all(a.same_as(b) for a, b in zip(back, items, strict=True)) and len(back) == 5
    assert back_home is not None and math.isclose(back_home.lat, HOME.lat, abs_tol=1e-7)
    # A second pass through the wire never stacks a second home.
    again = to_wire(back, "ardupilot", MAV_MISSION_TYPE_MISSION, back_home)
    assert len(again) == len(wire)
    assert sum(item.frame == MAV_FRAME_GLOBAL and item.seq == 0 for item in again) == 1


@pytest.mark.parametrize("autopilot", ["px4", "generic"])
def test_px4_and_generic_take_the_first_item_at_seq0(autopilot):
    items = waypoints(4)
    wire = to_wire(items, autopilot, MAV_MISSION_TYPE_MISSION, HOME)
    assert MAV_FRAME_GLOBAL_RELATIVE_ALT in [item.frame for item in wire]
    assert [item.frame for item in wire] == [float_frame(item.frame) for item in items]
    assert all(a.same_as(replace(b, frame=a.frame)) for a, b in zip(wire, items, strict=True))
    assert from_wire(wire, autopilot, MAV_MISSION_TYPE_MISSION) == (items, None)


def test_fence_never_carries_home_even_on_ardupilot():
    fence = [replace(item, mission_type=MAV_MISSION_TYPE_FENCE) for item in waypoints(3)]
    wire = to_wire(fence, "ardupilot", MAV_MISSION_TYPE_FENCE, HOME)
    assert len(wire) == 3 and from_wire(wire, "ardupilot", MAV_MISSION_TYPE_FENCE)[1] is None


def test_heartbeat_autopilot_names():
    assert [autopilot_from_heartbeat(v) for v in (3, 12, 0, 8)] == [
        "ardupilot", "px4", "generic", "generic"]


def test_verification_accepts_float_rounding_and_nan():
    items = waypoints(4)
    echoed = [replace(item, z=item.z + 1e-6, param1=item.param1 + 1e-7) for item in items]
    verify_items(items, echoed, "mission", "px4", MAV_MISSION_TYPE_MISSION)


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4", "generic"])
def test_verification_compares_frames_by_meaning(autopilot):
    items = waypoints(3)
    reported = [replace(item, frame=float_frame(item.frame)) for item in items]
    verify_items(items, reported, "mission", autopilot, MAV_MISSION_TYPE_MISSION)
    moved = [replace(reported[0], frame=MAV_FRAME_GLOBAL), *reported[1:]]
    with pytest.raises(VerificationError, match=r"item 0 differs.*frame"):
        verify_items(items, moved, "mission", autopilot, MAV_MISSION_TYPE_MISSION)


def test_verification_at_ardupilot_resolution():
    """ArduPilot keeps centimetres (truncated) and drops waypoint params 2-4: that is
    equal; a centimetre more is not, and on PX4 (float32) a millimetre less is not."""
    sent = [replace(item, command=MAV_CMD_NAV_WAYPOINT, frame=MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                    z=26.929, param2=1.0, param3=0.7) for item in waypoints(2)]
    kept = [replace(item, z=26.92, param2=0.0, param3=0.0) for item in sent]
    verify_items(sent, kept, "mission", "ardupilot", MAV_MISSION_TYPE_MISSION)
    with pytest.raises(VerificationError, match=r"z 26.929→26.93"):
        verify_items(sent, [replace(item, z=26.93) for item in kept], "mission",
                     "ardupilot", MAV_MISSION_TYPE_MISSION)
    with pytest.raises(VerificationError, match=r"item 0 differs.*z"):
        verify_items(sent, kept, "mission", "px4", MAV_MISSION_TYPE_MISSION)


def test_verification_names_the_first_differing_item():
    items = waypoints(6)
    changed = list(items)
    changed[3] = replace(items[3], x=items[3].x + 1)
    changed[4] = replace(items[4], z=99.0)
    with pytest.raises(VerificationError, match=r"mission item 3 differs.*\bx\b") as err:
        verify_items(items, changed, "mission", "px4", MAV_MISSION_TYPE_MISSION)
    assert "\n" not in str(err.value)


def test_verification_catches_a_nan_turned_into_a_number():
    items = waypoints(3)
    changed = [items[0], replace(items[1], param4=0.0), items[2]]
    with pytest.raises(VerificationError, match="item 1 differs.*param4"):
        verify_items(items, changed, "mission", "px4", MAV_MISSION_TYPE_MISSION)


def test_verification_catches_an_incomplete_read_back():
    items = waypoints(5)
    with pytest.raises(VerificationError, match="holds 3 fence items, 5 were sent"):
        verify_items(items, items[:3], "fence", "px4", MAV_MISSION_TYPE_FENCE)


def test_nack_results_by_name():
    assert result_name(mavlink.MAV_MISSION_INVALID_PARAM1) == "MAV_MISSION_INVALID_PARAM1"
    assert result_name(mavlink.MAV_MISSION_NO_SPACE) == "MAV_MISSION_NO_SPACE"


def test_signing_key_files(tmp_path):
    raw = tmp_path / "raw.key"
    raw.write_bytes(bytes(range(32)))
    hexed = tmp_path / "hex.key"
    hexed.write_text(bytes(range(32)).hex() + "\n")
    assert read_signing_key(raw) == read_signing_key(hexed) == bytes(range(32))
    short = tmp_path / "short.key"
    short.write_text("abc")
    with pytest.raises(InputError, match="32 raw bytes or 64 hex digits"):
        read_signing_key(short)
    with pytest.raises(InputError, match="cannot read signing key"):
        read_signing_key(tmp_path / "missing.key")


@settings(max_examples=300, deadline=None)
@given(srtt=st.floats(0.0, 3.0), rttvar=st.floats(0.0, 1.0), retry=st.integers(0, 20))
def test_retry_timeouts_double_up_to_four_times_the_measured_one(srtt, rttvar, retry):
    """Loss on a radio link is not congestion: a resend waits at most 4 measured timeouts
    (2 doublings), never less than the first wait, never more than the 1.5 s ceiling;
    before any sample, the protocol's 1.5 s default."""
    measured = RoundTrip(srtt=srtt, rttvar=rttvar, samples=1)
    first = measured.timeout(0)
    assert FLOOR <= first <= CEILING
    assert first <= measured.timeout(retry) <= min(CEILING, 4 * first) + 1e-12
    assert measured.timeout(retry) == min(CEILING, first * 2 ** min(retry, 2))
    assert RoundTrip().timeout(retry) == DEFAULT
