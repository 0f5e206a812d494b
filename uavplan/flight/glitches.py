"""Position glitches: jumps between samples that no vehicle can fly.

Two consecutive samples are *unflyable* when they lie farther apart than
:data:`MAX_SPEED` times the time between them plus :data:`JUMP_SLACK` (position
noise). A track is cut at every unflyable jump into pieces. A short piece (or run of
them: at most :data:`GLITCH_SAMPLES` samples and :data:`GLITCH_TIME` s) whose
neighbours agree with each other (one flyable step from the sample before it to the
sample after it), or that stands at the log's start or end beside a longer piece,
is a *glitch*: a bad
estimate, not a place the vehicle was; its samples are not judged and are reported
with their time. Every other cut is a *step* (the estimate moved and stayed, e.g. a
datum reset): both sides are judged, each on its own, never joined by a segment
the vehicle did not fly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_SPEED = 100.0  # m/s: faster than any small UAV flies
JUMP_SLACK = 20.0  # m: position noise allowed on top
GLITCH_SAMPLES = 10
GLITCH_TIME = 5.0  # s


@dataclass(frozen=True)
class Glitch:
    """Samples that jumped away and back (or stand alone at an end of the log)."""

    time: float  # s, the first glitched sample
    samples: int
    distance: float  # m, farthest from the sample before (after, at the start)
    quantity: str = "position"  # what jumped


@dataclass(frozen=True)
class Step:
    """An unflyable jump the samples after it agree with: the track is cut there."""

    time: float  # s, the first sample after the jump
    distance: float  # m


@dataclass(frozen=True)
class Cleaned:
    """``keep`` (N,) bool: samples judged; ``pieces``: index arrays judged one by one."""

    keep: np.ndarray
    pieces: list[np.ndarray]
    glitches: list[Glitch]
    steps: list[Step]


def clean(points: np.ndarray, time: np.ndarray, quantity: str = "position") -> Cleaned:
    """Glitches and steps of the polyline ``points`` (N, d) m at ``time`` (N,) s.

    Rounds until nothing changes: first the short pieces between two pieces that
    agree (a run of short pieces counting as one), then a short piece at either end
    of the log; the cuts left are steps.
    """
    n = len(points)
    keep = np.ones(n, bool)
    glitches: list[Glitch] = []
    while True:
        pieces = _pieces(points, time, np.flatnonzero(keep))
        if len(pieces) == 1:
            break
        bad = _between(points, time, pieces) or _at_ends(pieces, time)
        if not bad:
            break
        for run, ref in bad:
            keep[run] = False
            far = float(_norm(points[run] - points[ref]).max())
            glitches.append(Glitch(float(time[run[0]]), len(run), far, quantity))
    steps = [Step(float(time[b[0]]), float(_norm(points[b[0]] - points[a[-1]])))
             for a, b in zip(pieces[:-1], pieces[1:], strict=True)]
    return Cleaned(keep, pieces, sorted(glitches, key=lambda g: g.time), steps)


def _pieces(points: np.ndarray, time: np.ndarray, kept: np.ndarray) -> list[np.ndarray]:
    """``kept`` (indices) cut at every unflyable jump between consecutive kept samples."""
    if not len(kept):
        return []
    jump = _norm(np.diff(points[kept], axis=0))
    cuts = np.flatnonzero(jump > MAX_SPEED * np.diff(time[kept]) + JUMP_SLACK) + 1
    return np.split(kept, cuts)


def _short(run: np.ndarray, time: np.ndarray) -> bool:
    return len(run) <= GLITCH_SAMPLES and time[run[-1]] - time[run[0]] <= GLITCH_TIME


def _between(points, time, pieces) -> list[tuple[np.ndarray, int]]:
    """Runs of short pieces whose neighbours agree: (samples, a neighbour's index)."""
    found = []
    i = 1
    while i < len(pieces) - 1:
        for j in range(i, len(pieces) - 1):  # pieces i..j, then j + 1
            run = np.concatenate(pieces[i:j + 1])
            if not _short(run, time):
                break
            before, after = int(pieces[i - 1][-1]), int(pieces[j + 1][0])
            if _flyable(points, time, before, after):
                found.append((run, before))
                i = j + 1
                break
        i += 1
    return found


def _at_ends(pieces, time) -> list[tuple[np.ndarray, int]]:
    """A short first or last piece, when the other side is longer."""
    first, last = pieces[0], pieces[-1]
    if _short(first, time) and len(pieces[1]) > len(first):
        return [(first, int(pieces[1][0]))]
    if _short(last, time) and len(pieces[-2]) > len(last):
        return [(last, int(pieces[-2][-1]))]
    return []


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.nansum(np.square(v), axis=-1))


def _flyable(points: np.ndarray, time: np.ndarray, a: int, b: int) -> bool:
    gap = float(_norm(points[b] - points[a]))
    return gap <= MAX_SPEED * float(time[b] - time[a]) + JUMP_SLACK
