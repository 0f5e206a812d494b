"""Trim real SITL flight logs to the small fixtures in ``tests/flightlogs/sitl-*``.

How the logs were recorded (2026-12-14, instance 7, own temp dirs): the bundled
``missions/irchel-park.waypoints`` (ArduPilot) / ``.plan`` (PX4) of that day (copied
to ``tests/flightlogs/flown-irchel-park.*``) was uploaded with
``uavplan upload`` and flown in AUTO from arming to the automatic disarm after LAND,
by a pymavlink ground-station script that also wrote the tlog
(``mavutil.mavlink_connection(...).setup_logfile(path)``, MAVProxy's record layout)
and asked for GLOBAL_POSITION_INT at 10 Hz:

- ArduPilot Copter SITL (``../shared/ardupilot``, upstream 90700977c5),
  ``--model + --speedup 10 --home 47.3979219,8.5458589,488,0 -I 7 -w``: its tlog
  as recorded (``sitl-ardupilot.tlog``) and its DataFlash log trimmed here to
  ``FMT``/``FMTU``/``UNIT``/``MULT``/``MSG``/``MODE``/``POS`` records, bytes unchanged
  (``sitl-ardupilot.bin``).
- PX4 v1.16.0 SIH SITL, ``start.sh 47.3979219 8.5458589 488 DIR 7 4``: its ULog
  trimmed here to the definitions section (less its multi-part info messages: the
  boot console), the ``vehicle_global_position`` (every 12th message: ~10 Hz of its
  125 Hz) and ``home_position`` data and the logged strings, bytes of every kept
  message unchanged (``sitl-px4.ulg``).

Usage: ``python tests/trim_sitl_logs.py IN.BIN OUT.bin`` or ``IN.ulg OUT.ulg``.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

DATAFLASH_KEEP = {"FMT", "FMTU", "UNIT", "MULT", "MSG", "MODE", "POS"}
ULOG_TOPICS = {"vehicle_global_position": 12, "home_position": 1}  # topic -> keep every n-th


def trim_dataflash(data: bytes, keep: set[str] = DATAFLASH_KEEP) -> bytes:
    """The records of ``data`` whose message name is in ``keep``, in order, unchanged."""
    lengths, names = {128: 89}, {128: "FMT"}
    out = bytearray()
    i = 0
    while i + 3 <= len(data):
        if data[i:i + 2] != b"\xa3\x95":
            i += 1  # resynchronise on a damaged stretch
            continue
        kind = data[i + 2]
        if kind == 128:
            msg_type, length = data[i + 3], data[i + 4]
            lengths[msg_type] = length
            names[msg_type] = data[i + 5:i + 9].rstrip(b"\0").decode()
        length = lengths.get(kind)
        if length is None:
            i += 1
            continue
        if names[kind] in keep:
            out += data[i:i + length]
        i += length
    return bytes(out)


def trim_ulog(data: bytes, topics: dict[str, int] = ULOG_TOPICS) -> bytes:
    """Header, definitions and the data of ``topics`` (every n-th message), unchanged."""
    out = bytearray(data[:16])
    i = 16
    in_data = False
    wanted: dict[int, int] = {}  # msg_id -> keep every n-th
    seen: dict[int, int] = {}
    while i + 3 <= len(data):
        size, kind = struct.unpack_from("<HB", data, i)
        message = data[i:i + 3 + size]
        i += 3 + size
        kind = chr(kind)
        if kind == "A":
            in_data = True
            multi_id, msg_id = struct.unpack_from("<BH", message, 3)
            name = message[6:].decode()
            if name in topics and multi_id == 0:
                wanted[msg_id] = topics[name]
                out += message
            continue
        if kind == "D":
            msg_id = struct.unpack_from("<H", message, 3)[0]
            if msg_id in wanted:
                seen[msg_id] = seen.get(msg_id, -1) + 1
                if seen[msg_id] % wanted[msg_id] == 0:
                    out += message
            continue
        if kind in "LC" or (not in_data and kind != "M"):  # definitions; logged strings
            out += message
    return bytes(out)


if __name__ == "__main__":
    source, target = Path(sys.argv[1]), Path(sys.argv[2])
    raw = source.read_bytes()
    trimmed = trim_ulog(raw) if raw.startswith(b"ULog") else trim_dataflash(raw)
    target.write_bytes(trimmed)
    print(f"{source} ({len(raw)} bytes) -> {target} ({len(trimmed)} bytes)")
