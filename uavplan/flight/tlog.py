"""Position messages of a MAVLink telemetry log (``.tlog``), found fast and decoded by pymavlink.

A tlog is a sequence of records: the big-endian µs UNIX time the ground station
received a packet, then the MAVLink 1 or 2 packet. Logs people have hold junk too
(a prefix written before the link was up, torn packets), so the packets of the
wanted messages are found wherever they are: every MAVLink start byte whose header
names one of them is a candidate, and pymavlink's own ``MAVLink.decode`` (length,
checksum with the message's CRC extra) accepts or rejects it. Only those few
thousand packets are decoded, not the whole log.

How much is junk is counted the way pymavlink's ``mavmmaplog`` indexes a tlog:
from the start, record after record by the length in each header, sliding one
byte at a time over bytes that are not a record; the bytes slid over are junk.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_STX_V2, _STX_V1 = 0xFD, 0xFE
_SIGNED = 0x01  # MAVLink 2 incompat flag: a 13-byte signature follows the checksum
_SIGNATURE = 13
_STAMP = 8  # bytes of a record's receive time
_BLOCK = 1 << 23  # bytes scanned per numpy pass (bounds the temporary arrays)


@dataclass(frozen=True)
class Packets:
    """Decoded packets of one message type, in file order.

    ``fields`` maps a field name to an (N,) array; ``system``/``component`` (N,) the
    sender; ``received`` (N,) UNIX s.
    """

    name: str
    system: np.ndarray
    component: np.ndarray
    received: np.ndarray
    fields: dict[str, np.ndarray]
    rejected: int  # candidates whose length or checksum pymavlink rejected

    def __len__(self) -> int:
        return int(self.received.shape[0])


@dataclass(frozen=True, eq=False)
class TlogScan:
    """A tlog's packet index: :meth:`packets` decodes one message type on demand."""

    data: np.ndarray  # the file's bytes
    starts: np.ndarray  # candidate packet offsets
    lengths: np.ndarray  # their packet lengths, bytes
    ids: np.ndarray  # their message ids
    records: int  # MAVLink records found walking the log
    junk: int  # bytes that are not part of a record
    junk_runs: int  # places junk was met

    @property
    def size(self) -> int:
        return len(self.data)

    def packets(self, name: str, fields: tuple[str, ...]) -> Packets:
        """Every ``name`` packet pymavlink accepts, with ``fields``, in file order."""
        from pymavlink.dialects.v20 import ardupilotmega as mavlink

        kind = getattr(mavlink, f"MAVLink_{name.lower()}_message")
        pick = np.flatnonzero(self.ids == kind.id)
        return _decode(mavlink.MAVLink(None), self.data, self.starts[pick],
                       self.lengths[pick], name, fields)


def scan_tlog(path: str) -> TlogScan:
    """Index the tlog at ``path`` (module docstring)."""
    data = np.fromfile(path, dtype=np.uint8)
    starts, lengths, ids = _headers(data)
    return TlogScan(data, starts, lengths, ids, *_walk(starts, lengths, len(data)))


def looks_like_tlog(head: bytes, chained: int = 3) -> bool:
    """True when ``head`` (a file's first bytes) holds ``chained`` tlog records in a row
    that pymavlink decodes (checksums right), wherever they start (after junk)."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    data = np.frombuffer(head, dtype=np.uint8)
    starts, lengths, _ = _headers(data)
    if len(starts) < chained:
        return False
    expected = starts + lengths + _STAMP
    nxt = np.minimum(np.searchsorted(starts, expected), len(starts) - 1)
    linked = starts[nxt] == expected
    mav = mavlink.MAVLink(None)
    for first in np.flatnonzero(linked).tolist():
        chain = [first]
        while len(chain) < chained and linked[chain[-1]]:
            chain.append(int(nxt[chain[-1]]))
        if len(chain) < chained:
            continue
        try:
            for k in chain:
                mav.decode(bytearray(head[starts[k]:starts[k] + lengths[k]]))
        except Exception:  # pymavlink's MAVError, struct errors: not MAVLink here
            continue
        return True
    return False


def _headers(data: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every possible packet start (after a record time): offset, packet length, message id."""
    n = len(data)
    parts = []
    for first in range(_STAMP, n, _BLOCK):
        block = data[first:first + _BLOCK]
        parts.append(np.flatnonzero((block == _STX_V2) | (block == _STX_V1)) + first)
    starts = np.concatenate(parts) if parts else np.zeros(0, np.intp)
    v2 = data[starts] == _STX_V2
    starts = starts[np.where(v2, starts + 10, starts + 6) <= n]  # the whole header is there
    v2 = data[starts] == _STX_V2
    ids = data[np.minimum(starts + 5, n - 1)].astype(np.int32)  # MAVLink 1
    lengths = data[starts + 1].astype(np.int64) + 8
    s2 = starts[v2]
    ids[v2] = (data[s2 + 7].astype(np.int32) | data[s2 + 8].astype(np.int32) << 8
               | data[s2 + 9].astype(np.int32) << 16)
    lengths[v2] += 4 + np.where(data[s2 + 2] & _SIGNED, _SIGNATURE, 0)
    return starts, lengths, ids


def _walk(starts: np.ndarray, lengths: np.ndarray, size: int) -> tuple[int, int, int]:
    """Records, junk bytes and junk runs met walking the log as pymavlink indexes it.

    From each record the walk goes to the first candidate at or after the record's
    end (the next record, or past junk): a pointer per candidate. The records walked
    are the pointers' orbit from the first candidate, found by doubling (after round j
    the first 2^j records are marked) instead of one step at a time.
    """
    n = len(starts)
    if not n:
        return 0, size, 1 if size else 0
    expected = starts + lengths + _STAMP  # where the next record's packet starts
    following = np.append(np.searchsorted(starts, expected), n)  # n: past the end
    walked = np.zeros(n + 1, bool)
    walked[0] = True
    jump = following
    while not walked[n]:
        walked[jump[walked]] = True
        jump = jump[jump]
    chain = np.flatnonzero(walked[:n])
    covered = int((np.minimum(expected[chain] - _STAMP, size) - (starts[chain] - _STAMP)).sum())
    nxt = following[chain[:-1]]
    runs = int(starts[0] > _STAMP) + int((starts[nxt] != expected[chain[:-1]]).sum())
    runs += int(expected[chain[-1]] - _STAMP < size)  # junk after the last record
    return len(chain), size - covered, runs


def _decode(mav, data: np.ndarray, starts: np.ndarray, lengths: np.ndarray, name: str,
            wanted: tuple[str, ...]) -> Packets:
    """Decode the candidate packets with pymavlink; those it rejects are counted."""
    ends = starts + lengths
    fits = ends <= len(data)
    rejected = int((~fits).sum())
    starts, ends = starts[fits], ends[fits]
    rows: list[tuple] = []
    kept: list[int] = []
    for k, (s, e) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        try:
            msg = mav.decode(bytearray(data[s:e].tobytes()))
        except Exception:  # pymavlink's MAVError and struct errors: not this message
            rejected += 1
            continue
        if msg.get_type() != name:
            rejected += 1
            continue
        rows.append((msg.get_srcSystem(), msg.get_srcComponent(),
                     *(getattr(msg, f) for f in wanted)))
        kept.append(k)
    table = np.array(rows, dtype=float).reshape(-1, 2 + len(wanted))
    stamp_at = starts[kept] - _STAMP
    received = np.zeros(len(kept), np.uint64)
    for b in range(_STAMP):
        received = received << np.uint64(8) | data[stamp_at + b].astype(np.uint64)
    return Packets(name, table[:, 0].astype(int), table[:, 1].astype(int),
                   received.astype(float) / 1e6,
                   {f: table[:, 2 + i] for i, f in enumerate(wanted)}, rejected)
