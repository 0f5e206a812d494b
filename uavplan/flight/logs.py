"""Flight logs: the position track a vehicle recorded, from any of three log formats.

:func:`read_flights` reads every position message a log holds, the way the
reference readers do, and returns one :class:`Track` per flight (per boot):

- a MAVLink telemetry log (``.tlog``, as MAVProxy, QGroundControl and Mission
  Planner write it: each packet preceded by its big-endian µs UNIX receive time):
  the packets found and checked by :mod:`uavplan.flight.tlog` (pymavlink decodes
  them; junk between records is skipped and counted);
- an ArduPilot DataFlash log (``.bin``), by pymavlink's ``DFReader`` (every message
  defined by the log's own ``FMT`` records; bad bytes skipped and counted);
- a PX4 ULog (``.ulg``), by pyulog.

Position source, best first (the report names it): the autopilot's fused estimate
(``GLOBAL_POSITION_INT``: lat/lon 1e-7 deg, ``alt`` mm AMSL, ``relative_alt`` mm
above home; ``POS``: ``Lat``, ``Lng`` deg, ``Alt`` m AMSL, ``RelHomeAlt`` m;
``vehicle_global_position``: deg, m AMSL, samples PX4 flags invalid dropped), then
the GPS (``GPS_RAW_INT``; ``GPS``; ``vehicle_gps_position``, then ``sensor_gps``),
whose samples without a 3D fix (fix type < 3) are not used and are counted. Of a
tlog, the first system and component that sends the message is used. A ULog's
relative altitude is ``alt`` minus the ``home_position`` in effect (NaN before PX4
sets home).

The format is told by content: ULog's ``ULog`` magic, DataFlash's 0xA3 0x95 record
header, a MAVLink start byte (0xFE or 0xFD) after the tlog's 8-byte timestamp, or
three tlog records in a row in its first 64 KiB (after junk); the extension decides
only when the content does not. Time is the autopilot's time since
boot (s), the clock its estimator stamps positions with; samples are put in time
order and split into flights where the clock restarts (:mod:`uavplan.flight.clock`).
Samples without a position (latitude and longitude both 0, as autopilots send
before they have one, or NaN) are dropped; samples at an impossible place (|lat| >
90 or |lon| > 180 deg, e.g. INT32_MAX) are dropped and reported as glitches with
their time. Every fault raises
:class:`~uavplan.core.errors.InputError` with one line naming the file.
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import InputError, UavplanError
from .clock import LATE_TOLERANCE, split_boots, time_glitches

TLOG = "MAVLink telemetry log"
DATAFLASH = "ArduPilot DataFlash log"
ULOG = "PX4 ULog"
FORMATS = (TLOG, DATAFLASH, ULOG)
_BY_SUFFIX = {".tlog": TLOG, ".bin": DATAFLASH, ".ulg": ULOG}
_ULOG_MAGIC = b"ULog\x01\x12\x35"
_DATAFLASH_HEAD = b"\xa3\x95"
_MAVLINK_STX = (0xFE, 0xFD)
_SNIFF_BYTES = 1 << 16  # bytes searched for tlog records after junk
FIX_3D = 3  # GPS fix type (MAVLink GPS_FIX_TYPE, ArduPilot GPS Status, PX4 fix_type): 3D fix
# the messages a format's positions come from, best first; the first of each is fused
SOURCES = {
    TLOG: ("GLOBAL_POSITION_INT", "GPS_RAW_INT"),
    DATAFLASH: ("POS", "GPS"),
    ULOG: ("vehicle_global_position", "vehicle_gps_position", "sensor_gps"),
}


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
    flight: int = 1  # this flight's number in the log (1 = the first boot)
    flights: int = 1  # flights (boots with positions or without) in the log
    impossible: list[tuple[float, float, float]] = field(default_factory=list)
    # (time s, lat, lon) of samples dropped for an impossible position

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
    from .tlog import looks_like_tlog

    with path.open("rb") as handle:
        if looks_like_tlog(handle.read(_SNIFF_BYTES)):  # records after junk
            return TLOG
    by_suffix = _BY_SUFFIX.get(path.suffix.lower())
    if by_suffix is None:
        raise FlightLogError(
            f"{path}: not a flight log: neither ULog, DataFlash nor MAVLink telemetry content"
            " (expected .tlog, .bin or .ulg)"
        )
    return by_suffix


@dataclass
class _Samples:
    """One message's samples: (N, 6) time s, lat, lon deg, alt m AMSL, relative alt m,
    UNIX receive s; ``fix`` (N,) GPS fix type or None (a fused estimate)."""

    message: str
    table: np.ndarray
    fix: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)

    def positioned(self) -> np.ndarray:
        lat, lon = self.table[:, 1], self.table[:, 2]
        return np.isfinite(self.table[:, :4]).all(axis=1) & ~((lat == 0) & (lon == 0))


def read_flights(path: str | Path) -> list[Track]:
    """The flights of the log at ``path``, one :class:`Track` each (module docstring).

    A flight without a usable position is left out with a note on the others; a log
    with none in any flight raises :class:`FlightLogError` saying why.
    """
    path = Path(path)
    kind = sniff_format(path)
    reader = {TLOG: _read_tlog, DATAFLASH: _read_dataflash, ULOG: _read_ulog}[kind]
    chatter = io.StringIO()
    try:
        with _captured(chatter):
            sources = reader(path)
    except UavplanError:
        raise
    except Exception as err:  # third-party parsers fail in many ways on a damaged file
        raise FlightLogError(f"{path}: cannot read {kind}: {_reason(err)}") from None
    notes = _chatter_notes(chatter.getvalue())
    return _assemble(path, kind, _choose(path, kind, sources), notes)


def read_track(path: str | Path) -> Track:
    """The track of a log that holds one flight (see :func:`read_flights`)."""
    flights = read_flights(path)
    if len(flights) > 1:
        raise FlightLogError(f"{path}: the log holds {flights[0].flights} flights (the"
                             " autopilot rebooted): read them with read_flights")
    return flights[0]


def _choose(path: Path, kind: str, sources: list[_Samples]) -> _Samples:
    """The best source with a position (fused first), or the error saying why none has."""
    for source in sources:
        if source.positioned().any() and (source.fix is None or (source.fix >= FIX_3D).any()):
            if source is not sources[0]:
                source.notes.append(f"no fused position ({sources[0].message} holds none):"
                                    f" the GPS's {source.message} is used")
            return source
    held = [s for s in sources if len(s.table)]
    if not held:
        names = " / ".join(SOURCES[kind])
        raise FlightLogError(f"{path}: no {names} messages: the {kind} holds no positions")
    source = held[0]
    if source.fix is not None and source.positioned().any():
        raise FlightLogError(f"{path}: none of the {len(source.table)} {source.message}"
                             " messages has a 3D fix: the log holds no position to judge")
    raise FlightLogError(f"{path}: none of the {len(source.table)} {source.message} messages"
                         " holds a position (latitude and longitude are 0 or NaN: no fix)")


_TLOG_FIELDS = {
    "GLOBAL_POSITION_INT": ("time_boot_ms", "lat", "lon", "alt", "relative_alt"),
    "GPS_RAW_INT": ("time_usec", "lat", "lon", "alt", "fix_type"),
}


def _read_tlog(path: Path) -> list[_Samples]:
    """GLOBAL_POSITION_INT; GPS_RAW_INT is decoded only when that holds no position."""
    from .tlog import scan_tlog

    scan = scan_tlog(str(path))
    found = []
    for name, wanted in _TLOG_FIELDS.items():
        packets = scan.packets(name, wanted)
        f = packets.fields
        notes = []
        pick = (packets.system == packets.system[:1]) & (
            packets.component == packets.component[:1])
        if not pick.all():
            others = sorted(set(zip(packets.system[~pick].tolist(),
                                    packets.component[~pick].tolist(), strict=True)))
            names = ", ".join(f"{a}/{b}" for a, b in others)
            notes.append(f"used system/component {packets.system[0]}/"
                         f"{packets.component[0]}; ignored {name} from {names}")
        if name == "GLOBAL_POSITION_INT":
            table = np.column_stack([f["time_boot_ms"] / 1e3, f["lat"] * 1e-7, f["lon"] * 1e-7,
                                     f["alt"] / 1e3, f["relative_alt"] / 1e3, packets.received])
            fix = None
        else:  # time_usec: since boot or UNIX, the GPS's clock either way
            table = np.column_stack([f["time_usec"] / 1e6, f["lat"] * 1e-7, f["lon"] * 1e-7,
                                     f["alt"] / 1e3, np.full(len(packets), np.nan),
                                     packets.received])
            fix = f["fix_type"][pick]
        if packets.rejected:
            notes.append(f"{packets.rejected} damaged {name} packets skipped (pymavlink"
                         " rejected their length or checksum)")
        if scan.junk:
            notes.append(f"skipped {scan.junk:,} bytes of junk in {scan.junk_runs}"
                         f" place{'s' if scan.junk_runs > 1 else ''} (not MAVLink"
                         f" records; {scan.records:,} records read)")
        found.append(_Samples(name, table[pick], fix, notes))
        if found[-1].positioned().any():
            break
    return found


def _read_dataflash(path: Path) -> list[_Samples]:
    from pymavlink import DFReader

    log = DFReader.DFReader_binary(str(path))
    rows: dict[str, list[tuple[float, ...]]] = {"POS": [], "GPS": []}
    fix: list[float] = []
    try:
        while True:
            msg = log.recv_match(type=["POS", "GPS"])
            if msg is None:
                break
            name = msg.get_type()
            if name == "GPS" and getattr(msg, "I", 0) != 0:
                continue  # a second GPS instance
            relative = getattr(msg, "RelHomeAlt", getattr(msg, "RelAlt", float("nan")))
            rows[name].append((_dataflash_time(msg), msg.Lat, msg.Lng, msg.Alt, relative,
                               np.nan))
            if name == "GPS":
                fix.append(msg.Status)
    finally:
        log.close()
    pos, gps = (np.array(rows[n], dtype=float).reshape(-1, 6) for n in ("POS", "GPS"))
    return [_Samples("POS", pos), _Samples("GPS", gps, np.array(fix, dtype=float))]


def _dataflash_time(msg) -> float:
    """Time since boot (s) of a DataFlash message: ``TimeUS``, or ``T``/``TimeMS`` (ms)
    of old logs (ArduCopter 3.2, ArduPlane 3.1; a GPS's ``TimeMS`` is GPS time instead)."""
    if hasattr(msg, "TimeUS"):
        return msg.TimeUS / 1e6
    if hasattr(msg, "T"):
        return msg.T / 1e3
    if msg.get_type() != "GPS" and hasattr(msg, "TimeMS"):
        return msg.TimeMS / 1e3
    raise FlightLogError(f"{msg.get_type()} has no time since boot (TimeUS or T)")


def _read_ulog(path: Path) -> list[_Samples]:
    from pyulog import ULog

    names = [*SOURCES[ULOG], "home_position"]
    log = ULog(str(path), message_name_filter_list=names)
    home = _ulog_home(log)
    found = []
    for name in SOURCES[ULOG]:
        topics = [d for d in log.data_list if d.name == name]
        if not topics:
            found.append(_Samples(name, np.empty((0, 6)), None if name == SOURCES[ULOG][0]
                                  else np.zeros(0)))
            continue
        data = min(topics, key=lambda d: d.multi_id).data
        time = data["timestamp"] / 1e6
        if "latitude_deg" in data:  # sensor_gps layout (PX4 v1.14+)
            lat, lon = data["latitude_deg"].astype(float), data["longitude_deg"].astype(float)
            alt = data["altitude_msl_m"].astype(float)
        elif name == SOURCES[ULOG][0]:
            lat, lon, alt = (data[k].astype(float) for k in ("lat", "lon", "alt"))
        else:  # older vehicle_gps_position: 1e-7 deg, mm
            lat, lon = data["lat"] * 1e-7, data["lon"] * 1e-7
            alt = data["alt"] / 1e3
        if "lat_lon_valid" in data:  # PX4 v1.15+ flags an estimate it does not trust
            lat[data["lat_lon_valid"] == 0] = np.nan
        if "alt_valid" in data:
            alt[data["alt_valid"] == 0] = np.nan
        relative = np.full(time.shape, np.nan)
        notes = []
        if home is not None:
            k = np.searchsorted(home[0], time, side="right") - 1
            known = k >= 0
            relative[known] = alt[known] - home[1][k[known]]
        if np.isnan(relative).all():
            notes.append("the log has no home_position: relative altitude is unknown")
        table = np.column_stack([time, lat, lon, alt, relative, np.full(time.shape, np.nan)])
        fix = None if name == SOURCES[ULOG][0] else data["fix_type"].astype(float)
        found.append(_Samples(name, table, fix, notes))
    return found


def _ulog_home(log) -> tuple[np.ndarray, np.ndarray] | None:
    """Times (s) and AMSL altitudes (m) of the ULog's valid home positions, or None."""
    homes = [d for d in log.data_list if d.name == "home_position" and d.multi_id == 0]
    if not homes:
        return None
    home = homes[0].data
    valid = home["valid_alt"].astype(bool) if "valid_alt" in home else np.ones(
        home["timestamp"].shape, dtype=bool)
    return home["timestamp"][valid] / 1e6, home["alt"][valid].astype(float)


@contextlib.contextmanager
def _captured(sink: io.StringIO):
    """Collect what the parsers print into ``sink``: pymavlink and pyulog complain on
    stdout and stderr, pymavlink's compiled DataFlash indexer on file descriptor 2."""
    with tempfile.TemporaryFile() as spill:
        saved = os.dup(2)
        try:
            os.dup2(spill.fileno(), 2)
            with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
                yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            spill.seek(0)
            sink.write(spill.read().decode(errors="replace"))


def _chatter_notes(text: str) -> list[str]:
    """Notes from what the parsers printed: damaged data they skipped."""
    notes = []
    lines = text.splitlines()
    skipped = [int(w) for line in lines if line.startswith("Skipped ")
               for w in line.split()[1:2] if w.isdigit()]
    bad = sum(line.startswith("bad header") for line in lines)  # the indexer: 1 byte each
    if skipped or bad:
        count, places = (sum(skipped), len(skipped)) if skipped else (bad, "some")
        notes.append(f"skipped {count:,} bad bytes in {places} place"
                     f"{'' if places == 1 else 's'} (DFReader)")
    if "corrupt" in text.lower():
        notes.append("the log is damaged in places (pyulog skipped corrupt data)")
    return notes


def _assemble(path: Path, kind: str, source: _Samples, notes: list[str]) -> list[Track]:
    """The chosen source's samples -> one :class:`Track` per boot.

    Splits at reboots and puts late samples in order, then drops samples without a
    position, without a 3D fix (GPS) or at an impossible place.
    """
    message, table = source.message, source.table
    notes = [*notes, *source.notes]
    wrong = time_glitches(table[:, 0])
    if wrong.any():
        notes.append(f"dropped {int(wrong.sum())} {message} samples with an impossible time"
                     " (damaged records: a jump ahead and straight back)")
        table = table[~wrong]
        if source.fix is not None:
            source.fix = source.fix[~wrong]
    boots = split_boots(table[:, 0])
    tracks = []
    empty = []
    for number, boot in enumerate(boots, start=1):
        rows = table[boot.order]
        mine = notes.copy()
        if len(boots) > 1:
            mine.append(f"flight {number} of {len(boots)}: the autopilot rebooted (time since"
                        " boot starts over); each flight is judged on its own")
        keep = _Samples(message, rows).positioned()
        if not keep.all():
            mine.append(f"dropped {int((~keep).sum())} {message} samples without a position")
        if source.fix is not None:
            fix = source.fix[boot.order]
            unfixed = keep & (fix < FIX_3D)
            if unfixed.any():
                mine.append(f"{int(unfixed.sum())} {message} samples without a 3D fix (fix"
                            f" type < {FIX_3D}) not judged")
            keep &= ~unfixed
        lat, lon = rows[:, 1], rows[:, 2]
        impossible = keep & ((np.abs(lat) > 90) | (np.abs(lon) > 180))
        bad = [(float(t), float(a), float(b)) for t, a, b in rows[impossible, :3]]
        rows = rows[keep & ~impossible]
        if boot.late:
            mine.append(f"{boot.late} {message} samples arrived late (time since boot steps"
                        f" back by less than {LATE_TOLERANCE:g} s) and were put in time order")
        if boot.repeated:
            mine.append(f"dropped {boot.repeated} repeated {message} samples (the same time"
                        " again)")
        if not len(rows):
            empty.append(number)
            continue
        tracks.append(Track(
            time=rows[:, 0].copy(), lat=rows[:, 1].copy(), lon=rows[:, 2].copy(),
            alt=rows[:, 3].copy(), relative_alt=rows[:, 4].copy(), received=rows[:, 5].copy(),
            source=str(path), format=kind, message=message, notes=mine, flight=number,
            flights=len(boots), impossible=bad))
    if not tracks:
        raise FlightLogError(f"{path}: none of the {len(table)} {message} samples is a"
                             " position to judge (no fix, or at an impossible place)")
    if empty:
        names = ", ".join(map(str, empty))
        for track in tracks:
            track.notes.append(f"flight{'s' if len(empty) > 1 else ''} {names} of"
                               f" {len(boots)} hold{'' if len(empty) > 1 else 's'} no"
                               " position: not judged")
    return tracks


def _reason(err: Exception) -> str:
    text = getattr(err, "strerror", None) or str(err) or type(err).__name__
    return text.splitlines()[0] if text.strip() else type(err).__name__
