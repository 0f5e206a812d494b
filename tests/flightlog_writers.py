"""Test-only writers of the three flight-log formats ``uavplan.flight.logs`` reads.

- ``.tlog``: each record is the big-endian µs UNIX time it was received and the
  MAVLink packet, exactly as MAVProxy writes it (``struct.pack('>Q', usec) +
  msg.pack(mav)``), packets built by pymavlink.
- DataFlash ``.bin``: ArduPilot's record layout, 0xA3 0x95, message id, packed
  little-endian payload; an ``FMT`` record (id 128, ``BBnNZ``: type, length, name[4],
  format[16], columns[64]) defines every message first, ``FMT`` itself included. ``POS``
  is ArduPilot's ``QLLfff`` (TimeUS, Lat/Lng 1e-7 deg, Alt m AMSL, RelHomeAlt,
  RelOriginAlt m).
- ULog ``.ulg`` (PX4's spec, docs.px4.io "ULog File Format"): 16-byte header
  (``ULog`` 0x01 0x12 0x35, version 1, µs timestamp), a flag-bits ``B`` message,
  format ``F`` definitions, then ``A`` subscriptions and ``D`` data; every message is
  u16 size, u8 type, payload.

A *flight* is an (N, 5) array of time since boot s, lat deg, lon deg, alt m AMSL,
altitude above home m, at the resolution the logs record (1e-7 deg, 1 mm): the
committed fixtures are then the same bytes wherever they are written, although
pymap3d's floating-point results differ in the last bit between machines (numpy's
trigonometry is vectorised differently per CPU: the ULog fixture, which stores
doubles, once differed in one latitude and one longitude by 1 ulp).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pymap3d
from independent import file_legs
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from uavplan.world.scenario import Origin

BOOT_UNIX = 1_760_000_000.0  # s: the UNIX time the simulated autopilot booted


def fly(waypoints: np.ndarray, origin: Origin, speed: float = 5.0, rate: float = 10.0,
        ground: float = 0.0, wait: float = 5.0, home_alt: float | None = None) -> np.ndarray:
    """A flight along local ENU ``waypoints`` (m) at ``speed`` m/s, sampled at ``rate`` Hz.

    ``wait`` s on the ground before and after; ``ground`` is the local z of the
    ground the vehicle stands on; altitude above home is measured from ``home_alt``
    (default the first waypoint's AMSL altitude, where it armed).
    """
    waypoints = np.asarray(waypoints, dtype=float)
    legs = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    arrive = np.concatenate([[wait], wait + np.cumsum(legs) / speed])
    times = np.arange(0.0, arrive[-1] + wait, 1.0 / rate) + 3.0  # boots 3 s before the log
    local = np.column_stack([np.interp(times - 3.0, arrive, waypoints[:, i]) for i in range(3)])
    local[:, 2] += ground - waypoints[0, 2]
    # the scenario frame: x, y those of the point's foot at the origin's altitude (found
    # along the tangent plane's normal), z the altitude above it
    up = np.zeros(len(local))
    for _ in range(4):
        lat, lon, alt = pymap3d.enu2geodetic(local[:, 0], local[:, 1], up,
                                             origin.lat, origin.lon, origin.alt)
        up -= alt - origin.alt
    alt = origin.alt + local[:, 2]
    lat, lon, alt = np.round(lat, 7), np.round(lon, 7), np.round(alt, 3)
    home = alt[0] if home_alt is None else home_alt
    return np.column_stack([times, lat, lon, alt, np.round(alt - home, 3)])


def write_tlog(path: Path, flight: np.ndarray, system: int = 1, component: int = 1,
               heartbeat: bool = True) -> None:
    """``flight`` as GLOBAL_POSITION_INT (and a 1 Hz HEARTBEAT) in a MAVProxy-style tlog."""
    mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)
    out = bytearray()
    last_beat = -np.inf
    for t, lat, lon, alt, rel in flight:
        usec = int(round((BOOT_UNIX + t) * 1e6))
        if heartbeat and t - last_beat >= 1.0:
            beat = mav.heartbeat_encode(2, 3, 0, 0, 3)
            out += struct.pack(">Q", usec) + beat.pack(mav)
            last_beat = t
        msg = mav.global_position_int_encode(
            int(round(t * 1e3)), int(round(lat * 1e7)), int(round(lon * 1e7)),
            int(round(alt * 1e3)), int(round(rel * 1e3)), 0, 0, 0, 65535)
        out += struct.pack(">Q", usec) + msg.pack(mav)
    path.write_bytes(bytes(out))


_FMT_ID = 128
_FMT_LAYOUT = "<BBB4s16s64s"  # after the 2-byte head: id, then type, length, name, format, cols


def _fmt_record(msg_id: int, length: int, name: str, fmt: str, columns: str) -> bytes:
    return b"\xa3\x95" + struct.pack(_FMT_LAYOUT, _FMT_ID, msg_id, length, name.encode(),
                                     fmt.encode(), columns.encode())


def write_dataflash(path: Path, flight: np.ndarray) -> None:
    """``flight`` as ArduPilot ``POS`` records in a DataFlash ``.bin``."""
    pos_id, pos_struct = 1, struct.Struct("<Qiifff")
    out = bytearray()
    out += _fmt_record(_FMT_ID, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    out += _fmt_record(pos_id, 3 + pos_struct.size, "POS", "QLLfff",
                       "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt")
    for t, lat, lon, alt, rel in flight:
        out += b"\xa3\x95" + bytes([pos_id]) + pos_struct.pack(
            int(round(t * 1e6)), int(round(lat * 1e7)), int(round(lon * 1e7)), alt, rel, rel)
    path.write_bytes(bytes(out))


# ArduPilot's GPS record: ArduCopter 4.x (TimeUS first) and ArduCopter 3.3 (T last, ms)
GPS_LAYOUTS = {
    "4.x": ("QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U"),
    "3.3": ("BIHBcLLeeEefI", "Status,TimeMS,Week,NSats,HDop,Lat,Lng,RelAlt,Alt,Spd,GCrs,VZ,T"),
}
_DF_STRUCT = {"Q": "Q", "B": "B", "I": "I", "H": "H", "c": "h", "L": "i", "e": "i", "f": "f",
              "E": "I"}


def write_dataflash_gps(path: Path, flight: np.ndarray, status: np.ndarray,
                        layout: str = "4.x") -> None:
    """``flight`` as ArduPilot ``GPS`` records only (no ``POS``), fix ``status`` per sample."""
    fmt, columns = GPS_LAYOUTS[layout]
    gps_id = 2
    pack = struct.Struct("<" + "".join(_DF_STRUCT[c] for c in fmt))
    out = bytearray()
    out += _fmt_record(_FMT_ID, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    out += _fmt_record(gps_id, 3 + pack.size, "GPS", fmt, columns)
    for (t, lat, lon, alt, rel), fix in zip(flight, status, strict=True):
        values = {"TimeUS": int(round(t * 1e6)), "T": int(round(t * 1e3)), "I": 0,
                  "Status": int(fix), "Lat": int(round(lat * 1e7)), "Lng": int(round(lon * 1e7)),
                  "Alt": int(round(alt * 100)), "RelAlt": int(round(rel * 100)), "NSats": 10}
        row = [values.get(name, 0) for name in columns.split(",")]
        out += b"\xa3\x95" + bytes([gps_id]) + pack.pack(*row)
    path.write_bytes(bytes(out))


def write_tlog_gps(path: Path, flight: np.ndarray, fix: np.ndarray) -> None:
    """``flight`` as GPS_RAW_INT only (``fix`` type per sample), time_usec since boot."""
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    out = bytearray()
    for (t, lat, lon, alt, _rel), kind in zip(flight, fix, strict=True):
        msg = mav.gps_raw_int_encode(int(round(t * 1e6)), int(kind), int(round(lat * 1e7)),
                                     int(round(lon * 1e7)), int(round(alt * 1e3)), 80, 120,
                                     500, 9000, 10)
        out += struct.pack(">Q", int(round((BOOT_UNIX + t) * 1e6))) + msg.pack(mav)
    path.write_bytes(bytes(out))


def _ulog_message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(path: Path, flight: np.ndarray, home: bool = True) -> None:
    """``flight`` as ``vehicle_global_position`` (and, with ``home``, ``home_position``)."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _ulog_message(b"B", bytes(8) + bytes(8) + bytes(24))  # no compat/incompat flags
    out += _ulog_message(b"F", b"vehicle_global_position:uint64_t timestamp;double lat;"
                               b"double lon;float alt;float eph;")
    out += _ulog_message(b"F", b"home_position:uint64_t timestamp;double lat;double lon;"
                               b"float alt;bool valid_alt;")
    info = b"char[8] sys_name"
    out += _ulog_message(b"I", bytes([len(info)]) + info + b"PX4_SITL")
    out += _ulog_message(b"A", struct.pack("<BH", 0, 0) + b"vehicle_global_position")
    if home:
        out += _ulog_message(b"A", struct.pack("<BH", 0, 1) + b"home_position")
        first = flight[0]
        out += _ulog_message(b"D", struct.pack("<HQddfB", 1, int(round(first[0] * 1e6)) - 1,
                                               first[1], first[2], first[3] - first[4], 1))
    for t, lat, lon, alt, _rel in flight:
        out += _ulog_message(b"D", struct.pack("<HQddff", 0, int(round(t * 1e6)), lat, lon,
                                               alt, 0.5))
    path.write_bytes(bytes(out))


def write_ulog_gps(path: Path, flight: np.ndarray, fix: np.ndarray,
                   topic: str = "sensor_gps") -> None:
    """``flight`` as a GPS topic only, PX4 v1.14+ layout (``latitude_deg``, ``longitude_deg``,
    ``altitude_msl_m`` double; ``fix_type``), no home_position."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _ulog_message(b"B", bytes(8) + bytes(8) + bytes(24))
    out += _ulog_message(b"F", topic.encode() + b":uint64_t timestamp;double latitude_deg;"
                               b"double longitude_deg;double altitude_msl_m;uint8_t fix_type;")
    out += _ulog_message(b"A", struct.pack("<BH", 0, 0) + topic.encode())
    for (t, lat, lon, alt, _rel), kind in zip(flight, fix, strict=True):
        out += _ulog_message(b"D", struct.pack("<HQdddB", 0, int(round(t * 1e6)), lat, lon,
                                               alt, int(kind)))
    path.write_bytes(bytes(out))


# The committed fixtures in tests/flightlogs/: name -> local ENU waypoints (m) in
# missions/irchel-park.json, flown at 5 m/s, logged at 10 Hz. Regenerate with
#     python tests/flightlog_writers.py
ROOT = Path(__file__).resolve().parents[1]
FLOWN = ROOT / "tests" / "flightlogs"
FIXTURES = {
    # the route of the mission flown in SITL (tests/flightlogs/flown-irchel-park.waypoints,
    # a copy of the bundled mission of 2026-12-14): clean
    "clean": None,
    # start to goal in a straight line, through five NFZ
    "nfz": [[20, 20, 0], [20, 20, 10], [380, 370, 20], [380, 370, 0]],
    # out over the east edge and back: 40 m (8 s) outside the bounds
    "bounds": [[20, 20, 0], [20, 20, 10], [380, 30, 10], [420, 30, 10], [380, 30, 10],
               [380, 370, 20], [380, 370, 0]],
}


def fixture_flight(name: str) -> np.ndarray:
    """The flight of fixture ``name`` (see :data:`FIXTURES`).

    Built without uavplan's code (the mission's legs by ``tests/independent.py``,
    geodesy by pymap3d), so a change there does not change the fixtures.
    """
    origin = json.loads((ROOT / "missions" / "irchel-park.json").read_text())["origin"]
    route = FIXTURES[name]
    if route is None:
        route = file_legs(FLOWN / "flown-irchel-park.waypoints", ".waypoints", origin)
    return fly(np.array(route, dtype=float), Origin(**origin))


def write_fixtures(folder: Path) -> list[Path]:
    """Write every fixture as ``.tlog`` (and ``clean`` also as ``.bin`` and ``.ulg``)."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in FIXTURES:
        flight = fixture_flight(name)
        written.append(folder / f"{name}.tlog")
        write_tlog(written[-1], flight)
        if name == "clean":
            written += [folder / "clean.bin", folder / "clean.ulg"]
            write_dataflash(written[-2], flight)
            write_ulog(written[-1], flight)
    return written


if __name__ == "__main__":
    for path in write_fixtures(ROOT / "tests" / "flightlogs"):
        print(path.relative_to(ROOT))
