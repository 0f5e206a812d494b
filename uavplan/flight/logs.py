"""Flight logs: the position track a vehicle recorded, from any of three log formats.

:func:`read_track` reads

- a MAVLink telemetry log (``.tlog``, as MAVProxy, QGroundControl and Mission
  Planner write it: each packet preceded by its big-endian µs UNIX receive time),
  by pymavlink: ``GLOBAL_POSITION_INT`` (lat/lon 1e-7 deg, ``alt`` mm AMSL,
  ``relative_alt`` mm above home, ``time_boot_ms``) of the first system and
  component that sends one;
- an ArduPilot DataFlash log (``.bin``), by pymavlink's ``DFReader``: ``POS``
  (``Lat``, ``Lng`` deg, ``Alt`` m AMSL, ``RelHomeAlt`` m, ``TimeUS``);
- a PX4 ULog (``.ulg``), by pyulog: ``vehicle_global_position`` (``lat``, ``lon``
  deg, ``alt`` m AMSL, ``timestamp`` µs); relative altitude is ``alt`` minus the
  altitude of the ``home_position`` in effect at that time (NaN before PX4 sets
  home); samples PX4 flags invalid (``lat_lon_valid``, ``alt_valid``) are dropped.

into one :class:`Track`. The format is told by content: ULog's ``ULog`` magic,
DataFlash's 0xA3 0x95 record header, a MAVLink start byte (0xFE or 0xFD) after the
tlog's 8-byte timestamp; the extension decides only when the content does not.
Time is the autopilot's time since boot (s), in all three formats the clock its
estimator stamps positions with. Samples without a position (latitude and
longitude both 0, as autopilots send before they have one, or NaN) are dropped;
repeated samples (the same time again, e.g. one packet forwarded twice) keep the
first. Every fault raises :class:`~uavplan.core.errors.InputError` with one line naming
the file.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import InputError, UavplanError

TLOG = "MAVLink telemetry log"
DATAFLASH = "ArduPilot DataFlash log"
ULOG = "PX4 ULog"
FORMATS = (TLOG, DATAFLASH, ULOG)
_BY_SUFFIX = {".tlog": TLOG, ".bin": DATAFLASH, ".ulg": ULOG}
_ULOG_MAGIC = b"ULog\x01\x12\x35"
_DATAFLASH_HEAD = b"\xa3\x95"
_MAVLINK_STX = (0xFE, 0xFD)
REBOOT_STEP = 1.0  # s: time since boot falling by more than this means the autopilot rebooted


class FlightLogError(InputError):
    """A flight log is unreadable, empty or holds no usable position."""


@dataclass(frozen=True, eq=False)
class Track:
    """Positions a vehicle logged, in time order. Arrays (N,), float64.

    ``time`` s since the autopilot booted; ``lat``, ``lon`` WGS84 degrees; ``alt``
    m AMSL as the autopilot reports it; ``relative_alt`` m above its home (NaN
    where the log does not say); ``received`` UNIX s the ground station received
    the sample (a tlog's record time; NaN in the autopilot's own logs).
    """

    time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt: np.ndarray
    relative_alt: np.ndarray
    source: str  # file name
    format: str  # one of FORMATS
    message: str  # the log message the positions came from
    notes: list[str] = field(default_factory=list)  # what was dropped or assumed
    received: np.ndarray | None = None  # (N,) UNIX s, or None

    def __len__(self) -> int:
        return int(self.time.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return float(self.time[-1] - self.time[0]) if len(self) else 0.0


def sniff_format(path: str | Path) -> str:
    """The format of the log at ``path`` (one of :data:`FORMATS`), by content, then suffix."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            head = handle.read(16)
    except OSError as err:
        raise FlightLogError(f"{path}: cannot read flight log: {err.strerror or err}") from None
    if not head:
        raise FlightLogError(f"{path}: file is empty, expected a flight log")
    if head.startswith(_ULOG_MAGIC):
        return ULOG
    if head.startswith(_DATAFLASH_HEAD):
        return DATAFLASH
    if len(head) > 8 and head[8] in _MAVLINK_STX:
        return TLOG
    by_suffix = _BY_SUFFIX.get(path.suffix.lower())
    if by_suffix is None:
        raise FlightLogError(
            f"{path}: not a flight log: neither ULog, DataFlash nor MAVLink telemetry content"
            " (expected .tlog, .bin or .ulg)"
        )
    return by_suffix


def read_track(path: str | Path) -> Track:
    """Read the position track of the flight log at ``path`` (see the module docstring)."""
    path = Path(path)
    kind = sniff_format(path)
    reader = {TLOG: _read_tlog, DATAFLASH: _read_dataflash, ULOG: _read_ulog}[kind]
    chatter = io.StringIO()  # pymavlink and pyulog print parser complaints on stdout
    try:
        with contextlib.redirect_stdout(chatter):
            columns, message, notes = reader(path)
    except UavplanError:
        raise
    except Exception as err:  # third-party parsers fail in many ways on a damaged file
        raise FlightLogError(f"{path}: cannot read {kind}: {_reason(err)}") from None
    if "corrupt" in chatter.getvalue().lower():
        notes.append("the log is damaged in places (pyulog skipped corrupt data)")
    return _assemble(path, kind, message, columns, notes)


def _read_tlog(path: Path) -> tuple[np.ndarray, str, list[str]]:
    from pymavlink import mavutil

    log = mavutil.mavlogfile(str(path), robust_parsing=True)
    rows: list[tuple[float, ...]] = []
    source = None
    others: set[tuple[int, int]] = set()
    try:
        while True:
            msg = log.recv_match(type="GLOBAL_POSITION_INT")
            if msg is None:
                break
            sender = (msg.get_srcSystem(), msg.get_srcComponent())
            if source is None:
                source = sender
            if sender != source:
                others.add(sender)
                continue
            rows.append((msg.time_boot_ms / 1e3, msg.lat * 1e-7, msg.lon * 1e-7,
                         msg.alt / 1e3, msg.relative_alt / 1e3, msg._timestamp))
    finally:
        log.close()
    notes: list[str] = []
    if others:
        names = ", ".join(f"{s}/{c}" for s, c in sorted(others))
        notes.append(f"used system/component {source[0]}/{source[1]}; ignored"
                     f" GLOBAL_POSITION_INT from {names}")
    return np.array(rows, dtype=float).reshape(-1, 6), "GLOBAL_POSITION_INT", notes


def _read_dataflash(path: Path) -> tuple[np.ndarray, str, list[str]]:
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path))
    rows: list[tuple[float, ...]] = []
    try:
        while True:
            msg = log.recv_match(type="POS")
            if msg is None:
                break
            relative = getattr(msg, "RelHomeAlt", getattr(msg, "RelAlt", float("nan")))
            rows.append((msg.TimeUS / 1e6, msg.Lat, msg.Lng, msg.Alt, relative, np.nan))
    finally:
        log.close()
    return np.array(rows, dtype=float).reshape(-1, 6), "POS", []


def _read_ulog(path: Path) -> tuple[np.ndarray, str, list[str]]:
    from pyulog import ULog

    log = ULog(str(path), message_name_filter_list=["vehicle_global_position", "home_position"])
    positions = [d for d in log.data_list if d.name == "vehicle_global_position"]
    if not positions:
        return np.empty((0, 6)), "vehicle_global_position", []
    data = min(positions, key=lambda d: d.multi_id).data
    time = data["timestamp"] / 1e6
    alt = data["alt"].astype(float)
    lat, lon = data["lat"].astype(float), data["lon"].astype(float)
    if "lat_lon_valid" in data:  # PX4 v1.15+ flags an estimate it does not trust
        lat[data["lat_lon_valid"] == 0] = np.nan
    if "alt_valid" in data:
        alt[data["alt_valid"] == 0] = np.nan
    relative = np.full(time.shape, np.nan)
    homes = [d for d in log.data_list if d.name == "home_position" and d.multi_id == 0]
    notes = []
    if homes:
        home = homes[0].data
        valid = home["valid_alt"].astype(bool) if "valid_alt" in home else np.ones(
            home["timestamp"].shape, dtype=bool)
        home_time, home_alt = home["timestamp"][valid] / 1e6, home["alt"][valid].astype(float)
        k = np.searchsorted(home_time, time, side="right") - 1
        known = k >= 0
        relative[known] = alt[known] - home_alt[k[known]]
    if np.isnan(relative).all():
        notes.append("the log has no home_position: relative altitude is unknown")
    table = np.column_stack([time, lat, lon, alt, relative, np.full(time.shape, np.nan)])
    return table, "vehicle_global_position", notes


def _assemble(path: Path, kind: str, message: str, table: np.ndarray,
              notes: list[str]) -> Track:
    """(N, 6) time, lat, lon, alt, relative alt, UNIX time -> :class:`Track`.

    Drops samples without a position and repeats; refuses a log with a reboot.
    """
    if not len(table):
        raise FlightLogError(f"{path}: no {message} messages: the {kind} holds no positions")
    lat, lon = table[:, 1], table[:, 2]
    fixed = np.isfinite(table[:, :4]).all(axis=1) & ~((lat == 0) & (lon == 0))
    if not fixed.any():
        raise FlightLogError(f"{path}: none of the {len(table)} {message} messages holds a"
                             " position (latitude and longitude are 0 or NaN: no fix)")
    if not fixed.all():
        notes.append(f"dropped {int((~fixed).sum())} {message} samples without a position")
    table = table[fixed]
    time = table[:, 0]
    back = np.nonzero(np.diff(time) < -REBOOT_STEP)[0]
    if len(back):
        k = int(back[0])
        raise FlightLogError(
            f"{path}: time since boot falls from {time[k]:.3f} s to {time[k + 1]:.3f} s at"
            f" {message} sample {k + 1}: the autopilot rebooted; check each flight's log alone"
        )
    keep = time > np.maximum.accumulate(np.concatenate([[-np.inf], time[:-1]]))
    if not keep.all():
        notes.append(f"dropped {int((~keep).sum())} repeated or out-of-order {message} samples")
    table = table[keep]
    return Track(
        time=table[:, 0].copy(), lat=table[:, 1].copy(), lon=table[:, 2].copy(),
        alt=table[:, 3].copy(), relative_alt=table[:, 4].copy(), received=table[:, 5].copy(),
        source=str(path), format=kind, message=message, notes=notes,
    )


def _reason(err: Exception) -> str:
    text = getattr(err, "strerror", None) or str(err) or type(err).__name__
    return text.splitlines()[0] if text.strip() else type(err).__name__
