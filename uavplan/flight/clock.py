"""The autopilot's clock in a log: late packets put in order, reboots split the log.

Samples are stamped with the autopilot's time since boot (s). A ground station's
log holds them in the order they *arrived*: a radio that retries, or a router
that buffers, delivers some late, so time steps back a little and then carries
on. A reboot starts the clock again from zero: time falls, and stays down.

A damaged record can also carry a time that is simply wrong (a DataFlash record
torn by junk read as 4.8e12 s): a run of at most :data:`GLITCH_SAMPLES` samples
that jumps more than :data:`LATE_TOLERANCE` s ahead and is followed by a sample
within that tolerance of the one before the run is a *time glitch*: dropped and
counted (:func:`time_glitches`), before anything else.

The rule: a sample at most :data:`LATE_TOLERANCE` s older than the newest so far
is late and is put in its place; one older by more starts a new flight (the
autopilot rebooted). A flight's samples are then in time order, one per time
(a repeated time keeps the sample that arrived first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LATE_TOLERANCE = 5.0  # s: a sample older than the newest by more than this follows a reboot
GLITCH_SAMPLES = 10  # longest run of samples with a wrong time that is a glitch


@dataclass(frozen=True)
class Boot:
    """One flight of a log: the samples since one boot, in time order."""

    order: np.ndarray  # (n,) indices into the log's samples, time ascending, unique
    late: int  # samples that arrived out of time order and were put in place
    repeated: int  # samples whose time was already there (dropped)


def split_boots(time: np.ndarray) -> list[Boot]:
    """The log's flights (module docstring); ``time`` (N,) s in file order."""
    time = np.asarray(time, float)
    if not len(time):
        return []
    # a reboot where time falls below the newest so far by more than the tolerance;
    # the newest is then reset, so look for the falls one flight at a time
    starts = [0]
    rest = 0
    while True:
        newest = np.maximum.accumulate(time[rest:])
        fall = np.flatnonzero(time[rest:] < newest - LATE_TOLERANCE)
        if not len(fall):
            break
        rest += int(fall[0])
        starts.append(rest)
    bounds = [*starts, len(time)]
    boots = []
    for first, end in zip(bounds[:-1], bounds[1:], strict=True):
        t = time[first:end]
        order = np.argsort(t, kind="stable")
        unique = np.concatenate([[True], np.diff(t[order]) > 0])
        late = int((t < np.maximum.accumulate(t)).sum())
        boots.append(Boot(order[unique] + first, late, int((~unique).sum())))
    return boots


def time_glitches(time: np.ndarray) -> np.ndarray:
    """(N,) bool: samples whose time is a glitch (module docstring); ``time`` in file order."""
    time = np.asarray(time, float)
    bad = np.zeros(len(time), bool)
    with np.errstate(invalid="ignore"):
        ahead = np.flatnonzero(~(np.diff(time) <= LATE_TOLERANCE))  # NaN counts as ahead
    for k in ahead.tolist():  # few: one per jump
        if bad[k]:
            continue
        after = time[k + 2:k + 2 + GLITCH_SAMPLES]
        back = np.flatnonzero(np.abs(after - time[k]) <= LATE_TOLERANCE)
        if len(back):
            bad[k + 1:k + 2 + int(back[0])] = True
    return bad
