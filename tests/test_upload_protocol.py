"""Mission-protocol cases MissionRawServer never produces, against the scripted vehicle."""

from __future__ import annotations

import time

import pytest
from scripted_vehicle import Script, ScriptedVehicle, mavlink
from sim_vehicle import free_udp_port
from upload_support import HOME, mission, same_items

from uavplan.core.errors import LinkTimeoutError, VehicleRejectedError, VerificationError
from uavplan.link.connection import MavlinkLink
from uavplan.link.deadline import Deadline
from uavplan.link.protocol import ABORT_RTOS, FINAL_ACK_COPIES, RETRIES, MissionProtocol
from uavplan.link.roundtrip import DEFAULT, FLOOR
from uavplan.link.upload import download_mission, upload_mission
from uavplan.link.url import parse_url
from uavplan.link.wire import to_wire
from uavplan.mission.item import (
    MAV_FRAME_GLOBAL,
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    deg_to_e7,
)


def _upload(vehicle: ScriptedVehicle, planned, **options):
    return upload_mission(planned, parse_url(vehicle.url), timeout=10, **options)


def test_legacy_mission_request_is_answered_with_mission_item_int():
    planned = mission(6)
    with ScriptedVehicle(Script(legacy_requests=True)) as vehicle:
        _upload(vehicle, planned)
        assert {name for name, _ in vehicle.script.requests_seen} == {"MISSION_REQUEST"}
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])


def test_out_of_order_and_repeated_requests():
    planned = mission(8)
    with ScriptedVehicle(Script(shuffled_requests=True)) as vehicle:
        _upload(vehicle, planned)
        asked = [seq for _, seq in vehicle.script.requests_seen]
        assert asked[:4] == [7, 7, 6, 6]
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])


def test_ardupilot_heartbeat_puts_home_at_seq0():
    planned = mission(5, firmware="ardupilot")
    with ScriptedVehicle(Script(autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA)) as vehicle:
        report = _upload(vehicle, planned)
        assert report.autopilot == "ardupilot"
        stored = vehicle.stored[MAV_MISSION_TYPE_MISSION]
        assert len(stored) == 6
        assert (stored[0].frame, stored[0].x, stored[0].y) == (
            MAV_FRAME_GLOBAL, deg_to_e7(HOME.lat), deg_to_e7(HOME.lon))
        assert same_items(planned.items, download_mission(parse_url(vehicle.url)).items)


def test_px4_heartbeat_sends_the_first_item_at_seq0():
    planned = mission(5, firmware="px4")
    with ScriptedVehicle(Script(autopilot=mavlink.MAV_AUTOPILOT_PX4)) as vehicle:
        assert _upload(vehicle, planned).autopilot == "px4"
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])


def test_nack_names_the_result_and_the_item():
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, nack_seq=3)
    with ScriptedVehicle(script) as vehicle, pytest.raises(VehicleRejectedError) as err:
        _upload(vehicle, mission(6))
    # seq 3 on an ArduPilot wire is the file's item 2 (seq 0 is home).
    assert str(err.value) == "vehicle rejected mission item 2: MAV_MISSION_INVALID_PARAM1"


def test_a_vehicle_storing_something_else_fails_verification():
    with ScriptedVehicle(Script(alter_seq=4)) as vehicle, pytest.raises(VerificationError) as err:
        _upload(vehicle, mission(7))
    assert "mission item 4 differs" in str(err.value) and "z 11.0" in str(err.value)


def test_a_transfer_garbled_once_is_sent_again_and_verifies():
    """A lossy link can leave the vehicle holding something else once (MAVSDK's server
    under duplicated packets did): the list goes up again and verifies."""
    script = Script(alter_seq=4, alter_times=1)
    with ScriptedVehicle(script) as vehicle:
        report = _upload(vehicle, mission(7))
    assert report.verified["mission"] == 7 and report.attempts == 2 and script.alter_times == 0


def test_download_of_an_empty_vehicle_still_acks():
    with ScriptedVehicle() as vehicle:
        onboard = download_mission(parse_url(vehicle.url), timeout=10)
        assert onboard.items == [] and onboard.fence == [] and onboard.rally == []
        copies = FINAL_ACK_COPIES  # the closing ACK goes out more than once (lossy links)
        end = time.monotonic() + 2.0  # the vehicle thread reads the last ACK after we sent it
        while len(vehicle.acks_received) < 3 * copies and time.monotonic() < end:
            time.sleep(0.01)
        assert vehicle.acks_received == [(mavlink.MAV_MISSION_ACCEPTED, t)
                                         for t in (0, 1, 2) for _copy in range(copies)]


def test_signed_link():
    key = bytes(range(32))
    planned = mission(5)
    with ScriptedVehicle(Script(signing_key=key)) as vehicle:
        _upload(vehicle, planned, signing_key=key)
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])
        assert vehicle.received_signed and all(vehicle.received_signed)


def test_wrong_signing_key_finds_no_vehicle():
    with ScriptedVehicle(Script(signing_key=bytes(32))) as vehicle, \
            pytest.raises(LinkTimeoutError, match="no vehicle"):
        upload_mission(mission(3), parse_url(vehicle.url), timeout=1.5,
                       signing_key=bytes(range(32)))


def test_udpin_url_waits_for_a_vehicle_that_calls_in():
    port = free_udp_port()
    planned = mission(4)
    with ScriptedVehicle(device=f"udpout:127.0.0.1:{port}") as vehicle:
        upload_mission(planned, parse_url(f"udpin:127.0.0.1:{port}"), timeout=10)
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])


def test_tcp_url():
    port = free_udp_port()  # free for UDP; TCP on the same number is almost surely free
    planned = mission(4)
    with ScriptedVehicle(device=f"tcpin:127.0.0.1:{port}") as vehicle:
        upload_mission(planned, parse_url(f"tcp:127.0.0.1:{port}"), timeout=10)
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])


def test_clear_all_per_mission_type():
    planned = mission(4, fence=2)
    with ScriptedVehicle() as vehicle:
        upload_mission(planned, parse_url(vehicle.url), timeout=10)
        link = MavlinkLink(parse_url(vehicle.url), Deadline(10))
        try:
            link.wait_vehicle()
            MissionProtocol(link).clear(MAV_MISSION_TYPE_FENCE)
        finally:
            link.close()
        assert vehicle.stored[MAV_MISSION_TYPE_FENCE] == []
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])


def test_a_vehicle_falling_silent_gets_the_transfer_cancelled():
    with ScriptedVehicle(Script(stall_seq=3)) as vehicle:
        with pytest.raises(LinkTimeoutError, match="stopped requesting mission items after"):
            upload_mission(mission(6), parse_url(vehicle.url), timeout=10, attempts=1)
        end = time.monotonic() + 2.0
        while not vehicle.acks_received and time.monotonic() < end:
            time.sleep(0.01)
        assert vehicle.acks_received == [
            (mavlink.MAV_MISSION_OPERATION_CANCELLED, MAV_MISSION_TYPE_MISSION)]


def test_a_download_the_vehicle_dropped_starts_again_once_it_has_been_silent():
    """PX4 drops a transfer that heard no request for 5 s of its clock (1.25 s at SIH speed
    factor 4, or a busy link) and then ignores requests without a word: the download starts
    again after protocol.SILENCE of silence instead of asking RETRIES more times into it."""
    planned = mission(6, firmware="px4")
    with ScriptedVehicle(Script(autopilot=mavlink.MAV_AUTOPILOT_PX4)) as vehicle:
        _upload(vehicle, planned)
        vehicle.script.give_up_after = 2
        vehicle.ignored_requests.clear()
        held = download_mission(parse_url(vehicle.url), timeout=30)
        assert same_items(planned.items, held.items)
        assert vehicle.ignored_requests and set(vehicle.ignored_requests) == {2}
        assert len(vehicle.ignored_requests) < RETRIES


def test_a_late_invalid_sequence_nack_does_not_end_a_download():
    """ArduPilot NACKs an item sent ahead that it no longer waits for with
    MAV_MISSION_INVALID_SEQUENCE; one arriving late, during the read-back's
    MISSION_REQUEST_LIST or its first request, answers the upload, not the download."""
    planned = mission(6, firmware="ardupilot")
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA)
    with ScriptedVehicle(script) as vehicle:
        _upload(vehicle, planned)
        script.late_nack = True
        held = download_mission(parse_url(vehicle.url), timeout=10, attempts=1)
        assert same_items(planned.items, held.items)


def test_a_download_px4_starts_again_at_item_0_is_started_again_at_once():
    """PX4 answers a repeated MISSION_REQUEST_LIST mid-download (a duplicate held back by
    the link, or one resent while its count was on the way) with a fresh MISSION_COUNT and
    starts its transfer again at item 0; the request already on its way for a later item
    it then refuses with MAV_MISSION_ERROR and drops the transfer. With that NACK lost
    too, the download starts again on the fresh count instead of asking into the dropped
    transfer until protocol.SILENCE has passed."""
    planned = mission(8, firmware="px4")
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_PX4)
    with ScriptedVehicle(script) as vehicle:
        _upload(vehicle, planned)
        script.recount_after, script.refusal_lost = 3, True
        vehicle.ignored_requests.clear()
        held = download_mission(parse_url(vehicle.url), timeout=30, attempts=1)
        assert same_items(planned.items, held.items)
        assert vehicle.refused_requests == [3]
        assert vehicle.ignored_requests == []


def test_a_download_px4_dropped_with_an_error_is_asked_for_again_within_a_round_trip():
    """PX4 drops a download with MAV_MISSION_ERROR when a late duplicate of an earlier
    request reaches it, and is idle at once: the download asks for the list again after
    one round-trip timeout (late answers drain meanwhile), not after the 8 that an
    ArduPilot busy receiving a list needs (MAV_MISSION_DENIED)."""
    planned = mission(8, firmware="px4")
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_PX4)
    with ScriptedVehicle(script) as vehicle:
        _upload(vehicle, planned)
        script.refuse_after = 3
        vehicle.list_requests.clear()
        held = download_mission(parse_url(vehicle.url), timeout=30, attempts=1)
        assert same_items(planned.items, held.items)
        assert vehicle.refused_requests == [3]
        asked_again = [at for at in vehicle.list_requests if at > vehicle.refused_at[0]]
        assert asked_again[0] - vehicle.refused_at[0] < ABORT_RTOS * FLOOR


def test_px4_held_by_a_download_whose_acks_were_lost_is_released_by_the_upload():
    """PX4 stays in a finished download until a MISSION_ACK of its type arrives (or its
    5 s timeout passes) and answers a MISSION_COUNT for any list with MAV_MISSION_ERROR
    naming the download's type: the upload cancels that transfer and counts again at
    once, instead of counting into the refusal until the vehicle times out."""
    planned = mission(6, fence=2, firmware="px4")
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_PX4, lost_final_acks=FINAL_ACK_COPIES)
    with ScriptedVehicle(script) as vehicle:
        upload_mission(planned, parse_url(vehicle.url), timeout=10, attempts=1)
        assert same_items(planned.fence, vehicle.stored[MAV_MISSION_TYPE_FENCE])
        assert vehicle.busy_refusals == [MAV_MISSION_TYPE_FENCE]
        assert (mavlink.MAV_MISSION_OPERATION_CANCELLED,
                MAV_MISSION_TYPE_MISSION) in vehicle.acks_received


def test_mavsdk_clears_resend_on_the_measured_round_trip(monkeypatch):
    """--via mavsdk empties a list with MISSION_CLEAR_ALL; once uavplan's protocol has
    measured the link (it did a transfer MAVSDK failed), a lost clear is sent again after
    the link's round-trip timeout like every other message, not after the protocol's
    1.5 s default each time."""
    from mavsdk.plugins.mission_raw import MissionRawResult

    from uavplan.link import mavsdk_upload

    monkeypatch.setattr(mavsdk_upload.MavsdkMissions, "_wait",
                        lambda *_args: (MissionRawResult.TIMEOUT, None))
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_PX4, lost_clears=2)
    with ScriptedVehicle(script) as vehicle:
        upload_mission(mission(6, firmware="px4"), parse_url(vehicle.url), via="mavsdk",
                       timeout=20, attempts=1)
        assert len(vehicle.clears) == 4  # the fence's (two lost) and the rally list's
        assert vehicle.clears[2] - vehicle.clears[0] < DEFAULT


def test_a_mavsdk_download_ends_with_as_many_acks_as_uavplans_own():
    """PX4 stays in a finished download until a MISSION_ACK reaches it, refusing every
    other transfer; MAVSDK closes its download with one, uavplan's protocol with
    FINAL_ACK_COPIES (0.8 % all lost at 20 % loss): --via mavsdk adds the rest."""
    with ScriptedVehicle(Script(autopilot=mavlink.MAV_AUTOPILOT_PX4)) as vehicle:
        report = upload_mission(mission(6, firmware="px4"), parse_url(vehicle.url),
                                via="mavsdk", timeout=20, attempts=1)
        assert report.fallbacks == []
        accepted = (mavlink.MAV_MISSION_ACCEPTED, MAV_MISSION_TYPE_MISSION)
        end = time.monotonic() + 2.0
        while vehicle.acks_received.count(accepted) < FINAL_ACK_COPIES and (
                time.monotonic() < end):
            time.sleep(0.01)
        assert vehicle.acks_received.count(accepted) == FINAL_ACK_COPIES


def test_a_request_the_vehicle_repeated_on_its_own_is_not_timed():
    """PX4 asks again for an item by itself 0.25 s after a request it got no answer to
    (MissionRawServer after 0.5 s, ArduPilot after 1 s): a request that comes that late
    may answer nothing we sent, and timing it (as on the first exchange, before the link's
    round trip is known and our own resend waits 1.5 s) made every wait 0.4-0.8 s on a
    link of 1 ms (Karn's rule: only exchanges that are not ambiguous are timed)."""
    planned = mission(6, firmware="px4")
    script = Script(autopilot=mavlink.MAV_AUTOPILOT_PX4, lost_requests={0})
    with ScriptedVehicle(script) as vehicle:
        link = MavlinkLink(parse_url(vehicle.url), Deadline(10))
        try:
            link.wait_vehicle()
            protocol = MissionProtocol(link)
            protocol.upload(to_wire(planned.items, "px4", MAV_MISSION_TYPE_MISSION),
                            MAV_MISSION_TYPE_MISSION)
        finally:
            link.close()
        assert same_items(planned.items, vehicle.stored[MAV_MISSION_TYPE_MISSION])
        assert protocol.rtt.samples == len(planned.items) - 1  # every request but item 0's
