"""Mission transfers through MAVSDK's ``MissionRaw`` plugin (``--via mavsdk``).

Same interface as :class:`uavplan.link.protocol.MissionProtocol`, so the caller
applies the same autopilot conventions and the same verification. MAVSDK runs the
mission protocol itself; this module waits for it within the deadline. A transfer
MAVSDK does not finish (on a lossy link it resends a few times on fixed timeouts, then
reports TIMEOUT or PROTOCOL_ERROR, also when the vehicle aborted) is done again by
uavplan's own protocol over the same MAVSDK connection
(:mod:`uavplan.link.direct_link`), and :attr:`MavsdkMissions.fallbacks` says so;
its outcome, the vehicle's NACK included, is the answer. After one such fallback every
later transfer of the command goes to uavplan's protocol straight away (MAVSDK's fixed
timeouts failed on this link once; trying them again only spends the deadline).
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
from mavsdk.plugins.mavlink_direct import MavlinkDirect
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.plugins.mission_raw import MissionRaw, MissionRawResult

from ..core.errors import InputError, LinkTimeoutError, VehicleRejectedError
from ..mission.item import (
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_TYPE_RALLY,
    MissionItem,
)
from .deadline import Deadline
from .direct_link import DirectLink
from .protocol import (
    FINAL_ACK_COPIES,
    KIND,
    LinkStats,
    MissionProtocol,
    Progress,
)
from .roundtrip import RoundTrip
from .url import LinkUrl

MAV_STATE_BOOT = 1
MAV_MISSION_ACCEPTED = 0
MAV_AUTOPILOT_INVALID = 8
# Results that mean the link, not the vehicle's judgement, failed.
LINK_FAILURES = {
    MissionRawResult.TIMEOUT, MissionRawResult.NO_SYSTEM, MissionRawResult.BUSY,
    MissionRawResult.TRANSFER_CANCELLED,
}
MAVSDK_SHARE = 0.5  # of the time left: MAVSDK's transfer gets at most this,
MAVSDK_BUDGET = (2.0, 0.02)  # s, s per item: ... and at most this (a clean link needs ~1 ms/item)
# MAVSDK gets this long (s), at most this share of --timeout, to find a booted autopilot;
# then uavplan's protocol connects on its own (upload.open_vehicle) and says so
CONNECT_WAIT = 5.0
CONNECT_SHARE = 1 / 3
DOWNLOAD_GUESS = 100  # items a download is budgeted for when nothing was uploaded
AFTER_FALLBACK = "MAVSDK failed an earlier transfer"  # why a later one went to uavplan's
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
            wait = max(min(CONNECT_WAIT, deadline.remaining() * CONNECT_SHARE), 0.1)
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
            self._own = MissionProtocol(DirectLink(self._direct, self._target, self.autopilot,
                                                   deadline))
            self.fallbacks: list[str] = []  # "fence upload: TIMEOUT", one per fallback
            self._uploaded: dict[int, int] = {}  # items last uploaded, per mission type
        except BaseException:
            self._mavsdk.destroy()
            raise

    @property
    def stats(self) -> LinkStats:
        """Messages uavplan's fallback protocol sent (MAVSDK's own are not counted)."""
        return self._own.stats

    @property
    def rtt(self) -> RoundTrip:
        """The round trip uavplan's fallback protocol measured (none if it never ran)."""
        return self._own.rtt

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
        empty fence or rally list: NO_MISSION_AVAILABLE), sent by uavplan's protocol
        through MavlinkDirect: its resends follow the link's measured round trip."""
        self._own.clear(mission_type)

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
        what = f"{KIND[mission_type]} upload"
        self._uploaded[mission_type] = len(items)
        if self.fallbacks:
            self.fallbacks.append(f"{what}: {AFTER_FALLBACK}")
            self._own.upload(items, mission_type, first_index, progress)
            return
        result, _ = self._wait(lambda done: start(raw_items, lambda r, _ud: done(r, None)),
                               self._raw.cancel_mission_upload, what, len(items))
        if result != MissionRawResult.SUCCESS and not self.deadline.expired():
            self._fall_back(what, result)
            self._own.upload(items, mission_type, first_index, progress)
            return
        self._check(result, what)
        self._own.served[mission_type] = items  # a vehicle asking again gets them
        if progress is not None:
            progress(len(items), len(items))

    def download(self, mission_type: int, progress: Progress | None = None) -> list[MissionItem]:
        """The vehicle's ``mission_type`` list (wire numbering) via ``MissionRaw``."""
        if self.fallbacks:
            self.fallbacks.append(f"{KIND[mission_type]} download: {AFTER_FALLBACK}")
            return self._own.download(mission_type, progress)
        start = {
            MAV_MISSION_TYPE_MISSION: self._raw.download_mission_async,
            MAV_MISSION_TYPE_FENCE: self._raw.download_geofence_async,
            MAV_MISSION_TYPE_RALLY: self._raw.download_rallypoints_async,
        }[mission_type]
        result, raw_items = self._wait(
            lambda done: start(lambda r, data, _ud: done(r, data)),
            self._raw.cancel_mission_download, f"{KIND[mission_type]} download",
            self._uploaded.get(mission_type, DOWNLOAD_GUESS),
        )
        if result in (MissionRawResult.SUCCESS, MissionRawResult.NO_MISSION_AVAILABLE):
            # MAVSDK ends a download with one MISSION_ACK; a PX4 that missed it refuses
            # the next transfer for 5 s: send as many as uavplan's protocol does
            self._own.downloaded(mission_type, FINAL_ACK_COPIES - 1)
        if result == MissionRawResult.NO_MISSION_AVAILABLE:
            return []
        what = f"{KIND[mission_type]} download"
        if result != MissionRawResult.SUCCESS and not self.deadline.expired():
            self._fall_back(what, result)
            return self._own.download(mission_type, progress)
        self._check(result, what)
        items = [MissionItem.from_attributes(raw) for raw in raw_items]
        if progress is not None:
            progress(len(items), len(items))
        return items

    def _fall_back(self, what: str, result: MissionRawResult) -> None:
        """Note that uavplan's protocol does ``what`` after MAVSDK's ``result``; forget
        what the vehicle said to MAVSDK's transfer."""
        self.fallbacks.append(f"{what}: MAVSDK {result.name}")
        self._own.link.drain()

    def _wait(
        self, start: Callable[[Callable[[Any, Any], None]], None],
        cancel: Callable[[], Any], what: str, items: int,
    ) -> tuple[MissionRawResult, Any]:
        """Run an async MissionRaw call on ``items`` items. Cancel it if the deadline
        passes first (an error), or if it is not done within half the time left or
        MAVSDK_BUDGET (TIMEOUT, so that uavplan's protocol gets the rest)."""
        finished = threading.Event()
        outcome: list[tuple[MissionRawResult, Any]] = []

        def done(result: MissionRawResult, data: Any) -> None:
            outcome.append((result, data))
            finished.set()

        start(done)
        budget = MAVSDK_BUDGET[0] + MAVSDK_BUDGET[1] * items
        if not finished.wait(min(self.deadline.remaining() * MAVSDK_SHARE, budget)):
            with contextlib.suppress(MavsdkError):  # the transfer may be gone already
                cancel()
            if self.deadline.expired():
                raise LinkTimeoutError(f"link timeout: MAVSDK {what} did not finish in time")
            return MissionRawResult.TIMEOUT, None
        return outcome[0]

    @staticmethod
    def _check(result: MissionRawResult, what: str) -> None:
        if result == MissionRawResult.SUCCESS:
            return
        if result in LINK_FAILURES:
            raise LinkTimeoutError(f"link timeout: MAVSDK {what} failed: {result.name}")
        raise VehicleRejectedError(f"vehicle rejected the {what} (MAVSDK {result.name})")

    def close(self) -> None:
        self._own.link.close()
        self._mavsdk.destroy()


def _quiet(_level: object, _message: str, _file: str | None, _line: int) -> bool:
    """MAVSDK log handler that swallows its console output."""
    return True

