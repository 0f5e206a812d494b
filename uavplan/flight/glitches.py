"""Position glitches: jumps between samples that no vehicle can fly.

Two consecutive samples are *unflyable* when they lie farther apart than
:data:`MAX_SPEED` times the time between them plus :data:`JUMP_SLACK` (position
noise). A track is cut at every unflyable jump into pieces. A short piece
(at most :data:`GLITCH_SAMPLES` samples and :data:`GLITCH_TIME` s) whose
neighbours agree with each other (one flyable step from the sample before it to the
sample after it), or that stands at the log's start or end, is a *glitch*: a bad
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
    """Glitches and steps of the polyline ``points`` (N, d) m at ``time`` (N,) s."""
    n = len(points)
    jump = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cuts = np.flatnonzero(jump > MAX_SPEED * np.diff(time) + JUMP_SLACK) + 1
    if not len(cuts):
        return Cleaned(np.ones(n, bool), [np.arange(n)], [], [])
    edges = [0, *cuts.tolist(), n]
    pieces = [np.arange(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    keep = np.ones(n, bool)
    glitches: list[Glitch] = []
    i = 0
    while i < len(pieces):  # few pieces: one per jump
        piece = pieces[i]
        short = (len(piece) <= GLITCH_SAMPLES
                 and time[piece[-1]] - time[piece[0]] <= GLITCH_TIME)
        before = _last_kept(pieces[:i], keep)
        after = pieces[i + 1][0] if i + 1 < len(pieces) else None
        if short and len(pieces) > 1 and (before is None or after is None
                                          or _flyable(points, time, before, after)):
            keep[piece] = False
            ref = before if before is not None else after
            far = float(np.linalg.norm(points[piece] - points[ref], axis=1).max())
            glitches.append(Glitch(float(time[piece[0]]), len(piece), far, quantity))
        i += 1
    judged = [p[keep[p]] for p in pieces]
    judged = [p for p in judged if len(p)]
    merged = [judged[0]] if judged else []
    steps = []
    for piece in judged[1:]:
        a, b = merged[-1][-1], piece[0]
        if _flyable(points, time, a, b):  # a glitch between them is gone: one piece again
            merged[-1] = np.concatenate([merged[-1], piece])
        else:
            merged.append(piece)
            steps.append(Step(float(time[b]), float(np.linalg.norm(points[b] - points[a]))))
    return Cleaned(keep, merged, glitches, steps)


def _flyable(points: np.ndarray, time: np.ndarray, a: int, b: int) -> bool:
    gap = float(np.linalg.norm(points[b] - points[a]))
    return gap <= MAX_SPEED * float(time[b] - time[a]) + JUMP_SLACK


def _last_kept(pieces: list[np.ndarray], keep: np.ndarray) -> int | None:
    for piece in reversed(pieces):
        kept = piece[keep[piece]]
        if len(kept):
            return int(kept[-1])
    return None
