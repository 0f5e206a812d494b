"""Mission transfers through MAVSDK's ``MissionRaw`` plugin (``--via mavsdk``).

Same interface as :class:`uavplan.link.protocol.MissionProtocol`, so the caller
applies the same autopilot conventions and the same verification. MAVSDK runs the
mission protocol itself; this module only waits for it within the deadline and
maps its results onto uavplan's errors.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Callable
from typing import Any

from mavsdk import (
    Autopilot,
    ComponentType,
    Configuration,
    ConnectionResult,
    Mavsdk,
    MavsdkError,
    log_subscribe,
)
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.plugins.mission_raw import MissionRaw, MissionRawResult

from ..core.errors import InputError, LinkTimeoutError, VehicleRejectedError
from ..mission.item import (
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_TYPE_RALLY,
    MissionItem,
)
from .connection import VEHICLE_WAIT
from .deadline import Deadline
from .protocol import KIND, MAX_RETRIES, STEP_TIMEOUT, Progress, result_name
from .url import LinkUrl

MAV_STATE_BOOT = 1
MAV_MISSION_ACCEPTED = 0
MAV_AUTOPILOT_INVALID = 8
# Results that mean the link, not the vehicle's judgement, failed.
LINK_FAILURES = {
    MissionRawResult.TIMEOUT, MissionRawResult.NO_SYSTEM, MissionRawResult.BUSY,
    MissionRawResult.TRANSFER_CANCELLED,
}
AUTOPILOT_NAMES = {Autopilot.ARDUPILOT: "ardupilot", Autopilot.PX4: "px4"}


class MavsdkMissions:
    """A MAVSDK ground station connected to the first autopilot on ``url``."""

    def __init__(self, url: LinkUrl, deadline: Deadline) -> None:
        self.url = url
        self.deadline = deadline
        log_subscribe(_quiet)  # errors come back as results; keep stderr to one line
        self._mavsdk = Mavsdk(
            Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        )
        try:
            result = self._mavsdk.add_any_connection(url.mavsdk_url())
            if result != ConnectionResult.SUCCESS:
                raise InputError(f"cannot open {url} with MAVSDK: {result.name}")
            wait = max(min(VEHICLE_WAIT, deadline.remaining()), 0.1)
            end = time.monotonic() + wait
            system = self._mavsdk.first_autopilot(wait)
            if system is None:
                raise LinkTimeoutError(
                    f"no vehicle: no autopilot heartbeat on {url} within {wait:.3g} s"
                )
            self._direct = MavlinkDirect(system)
            self._wait_booted(end - time.monotonic(), wait)
            self.autopilot = AUTOPILOT_NAMES.get(system.autopilot_type(), "generic")
            self._target = (system.get_system_id(), 1)  # the autopilot component
            self._raw = MissionRaw(system)
        except BaseException:
            self._mavsdk.destroy()
            raise

    def _wait_booted(self, left: float, wait: float) -> None:
        """Wait until the autopilot's HEARTBEAT leaves ``MAV_STATE_BOOT`` (see
        :meth:`uavplan.link.connection.MavlinkLink.wait_vehicle` for why)."""
        booted = threading.Event()

        def heartbeat(message: Any, _user_data: Any) -> None:
            fields = json.loads(message.fields_json)
            if fields.get("autopilot") != MAV_AUTOPILOT_INVALID and (
                fields.get("system_status") != MAV_STATE_BOOT
            ):
                booted.set()

        subscription = self._direct.subscribe_message("HEARTBEAT", heartbeat)
        try:
            if not booted.wait(max(left, 0.0)):
                raise LinkTimeoutError(
                    f"vehicle on {self.url} still booting after {wait:.3g} s"
                    " (HEARTBEAT system_status MAV_STATE_BOOT)"
                )
        finally:
            self._direct.unsubscribe_message(subscription)

    def clear(self, mission_type: int) -> None:
        """Empty the vehicle's list with ``MISSION_CLEAR_ALL`` (MAVSDK refuses to upload an
        empty fence or rally list: NO_MISSION_AVAILABLE), sent through MavlinkDirect."""
        kind = KIND[mission_type]
        acked: list[int] = []
        answered = threading.Event()

        def ack(message: Any, _user_data: Any) -> None:
            fields = json.loads(message.fields_json)
            if fields.get("mission_type", 0) == mission_type:
                acked.append(int(fields.get("type", -1)))
                answered.set()

        request = MavlinkMessage(
            message_name="MISSION_CLEAR_ALL", system_id=0, component_id=0,
            target_system_id=self._target[0], target_component_id=self._target[1],
            fields_json=json.dumps({"target_system": self._target[0],
                                    "target_component": self._target[1],
                                    "mission_type": mission_type}),
        )
        subscription = self._direct.subscribe_message("MISSION_ACK", ack)
        try:
            for _attempt in range(MAX_RETRIES + 1):
                self._direct.send_message(request)
                if answered.wait(min(STEP_TIMEOUT, max(self.deadline.remaining(), 0.0))):
                    break
            else:
                raise LinkTimeoutError(
                    f"link timeout: the vehicle did not confirm clearing its {kind}")
        finally:
            self._direct.unsubscribe_message(subscription)
        if acked[0] != MAV_MISSION_ACCEPTED:
            raise VehicleRejectedError(
                f"vehicle refused to clear its {kind} list: {result_name(acked[0])}")

    def upload(
        self, items: list[MissionItem], mission_type: int, first_index: int = 0,
        progress: Progress | None = None, copies: int = 1,
    ) -> None:
        """Upload ``items`` (wire numbering) with ``MissionRaw``; errors as the pymavlink path.

        MAVSDK answers each request once; ``copies`` is accepted for the common
        interface and has no effect here.
        """
        start = {
            MAV_MISSION_TYPE_MISSION: self._raw.upload_mission_async,
            MAV_MISSION_TYPE_FENCE: self._raw.upload_geofence_async,
            MAV_MISSION_TYPE_RALLY: self._raw.upload_rally_points_async,
        }[mission_type]
        raw_items = [RawItem(**item.as_fields()) for item in items]
        if mission_type == MAV_MISSION_TYPE_MISSION and raw_items and not any(
            raw.current for raw in raw_items
        ):
            raw_items[0].current = 1  # MAVSDK refuses a mission without one (CURRENT_INVALID)
        result, _ = self._wait(lambda done: start(raw_items, lambda r, _ud: done(r, None)),
                               self._raw.cancel_mission_upload, f"{KIND[mission_type]} upload")
        self._check(result, f"{KIND[mission_type]} upload")
        if progress is not None:
            progress(len(items), len(items))

    def download(self, mission_type: int, progress: Progress | None = None) -> list[MissionItem]:
        """The vehicle's ``mission_type`` list (wire numbering) via ``MissionRaw``."""
        start = {
            MAV_MISSION_TYPE_MISSION: self._raw.download_mission_async,
            MAV_MISSION_TYPE_FENCE: self._raw.download_geofence_async,
            MAV_MISSION_TYPE_RALLY: self._raw.download_rallypoints_async,
        }[mission_type]
        result, raw_items = self._wait(
            lambda done: start(lambda r, data, _ud: done(r, data)),
            self._raw.cancel_mission_download, f"{KIND[mission_type]} download",
        )
        if result == MissionRawResult.NO_MISSION_AVAILABLE:
            return []
        self._check(result, f"{KIND[mission_type]} download")
        items = [MissionItem.from_attributes(raw) for raw in raw_items]
        if progress is not None:
            progress(len(items), len(items))
        return items

    def _wait(
        self, start: Callable[[Callable[[Any, Any], None]], None],
        cancel: Callable[[], Any], what: str,
    ) -> tuple[MissionRawResult, Any]:
        """Run an async MissionRaw call; cancel it if the deadline passes first."""
        finished = threading.Event()
        outcome: list[tuple[MissionRawResult, Any]] = []

        def done(result: MissionRawResult, data: Any) -> None:
            outcome.append((result, data))
            finished.set()

        start(done)
        if not finished.wait(self.deadline.remaining()):
            with contextlib.suppress(MavsdkError):  # the transfer may be gone already
                cancel()
            raise LinkTimeoutError(f"link timeout: MAVSDK {what} did not finish in time")
        return outcome[0]

    @staticmethod
    def _check(result: MissionRawResult, what: str) -> None:
        if result == MissionRawResult.SUCCESS:
            return
        if result in LINK_FAILURES:
            raise LinkTimeoutError(f"link timeout: MAVSDK {what} failed: {result.name}")
        raise VehicleRejectedError(f"vehicle rejected the {what} (MAVSDK {result.name})")

    def close(self) -> None:
        self._mavsdk.destroy()


def _quiet(_level: object, _message: str, _file: str | None, _line: int) -> bool:
    """MAVSDK log handler that swallows its console output."""
    return True

