"""Waypoint reduction: few straight legs that stay close to a dense path and clear every NFZ.

From the current path index ``i`` the next waypoint is the farthest sample ``j``
whose chord ``path[i] -> path[j]``

* passes within ``tolerance`` m of every sample between them,
* clears every NFZ surface by ``clearance + margin`` m (exact segment-sphere distance),
* has both ends inside the bounds (a box is convex, so then the whole chord is),
* with terrain, keeps the height band above the ground
  (:meth:`uavplan.world.terrain_scene.TerrainSetting.judge`).

Candidates are judged in blocks of ``_BLOCK`` chords with one matrix product each;
the search from ``i`` stops at the first block in which no chord meets the tolerance.
All lengths are metres in the scenario's local ENU frame.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import UnsafeMissionError
from ..world.scenario import Scenario

_BLOCK = 256  # chords judged per matrix product
_BOUNDS_SLACK = 1e-6  # m, the planner's own feasibility slack
_RUN = 16  # samples per run in the tolerance test's bounds
_SLACK = 1e-6  # m: a bound this far from the tolerance settles the test


def reduce_path(path: np.ndarray, scenario: Scenario, tolerance: float, margin: float) -> list[int]:
    """Indices into ``path`` (n, 3) of the kept waypoints, 0 and n - 1 included.

    ``margin`` (m) is added to the scenario's clearance, e.g. to absorb rounding of
    the waypoints to the 1e-7 degree resolution of mission items.
    Raises :class:`UnsafeMissionError` when even two neighbouring samples are too
    close to a zone or out of bounds.
    """
    kept = [0]
    last = len(path) - 1
    while kept[-1] < last:
        kept.append(_farthest_reach(path, kept[-1], scenario, tolerance, margin))
    return kept


def _farthest_reach(
    path: np.ndarray, i: int, scenario: Scenario, tolerance: float, margin: float
) -> int:
    best = None
    for first in range(i + 1, len(path), _BLOCK):
        ends = np.arange(first, min(first + _BLOCK, len(path)))
        close = _within(path, i, ends, tolerance)
        ok = close & _inside(path[ends], scenario)
        ok[ok] = _clear(path[i], path[ends[ok]], scenario, margin)
        if scenario.terrain is not None and ok.any():
            ok[ok] = _keeps_band(path[i], path[ends[ok]], scenario, margin)
        if ok.any():
            best = int(ends[ok][-1])
        if not close.any():
            break
    if best is None:
        raise UnsafeMissionError(
            f"path samples {i} -> {i + 1} come closer to an NFZ than the clearance"
            f" {scenario.clearance:g} m + {margin:g} m, or leave the bounds"
        )
    return best


def _max_deviation(path: np.ndarray, i: int, ends: np.ndarray) -> np.ndarray:
    """Largest distance (m) of samples strictly between ``i`` and each end to its chord.

    ``ends`` ascend: every sample before ``ends[0]`` lies between ``i`` and each end,
    so only the columns after it need the between mask. Computed in
    place, the same operations in the same order as the textbook projection."""
    inner = path[i + 1 : ends[-1]] - path[i]  # (K, 3) samples i+1 .. last end - 1
    if len(inner) == 0:
        return np.zeros(len(ends))
    chords = path[ends] - path[i]  # (B, 3)
    along = chords @ inner.T  # (B, K)
    chord2 = np.maximum((chords**2).sum(axis=1), 1e-300)[:, None]
    t = along / chord2
    np.maximum(t, 0.0, out=t)
    np.minimum(t, 1.0, out=t)
    off2 = 2.0 * t
    off2 *= along
    np.subtract((inner**2).sum(axis=1)[None, :], off2, out=off2)
    t *= t
    t *= chord2
    off2 += t
    shared = ends[0] - i - 1  # columns every chord spans
    tail = off2[:, shared:]
    tail[np.arange(i + 1 + shared, ends[-1])[None, :] >= ends[:, None]] = 0.0
    return np.sqrt(np.maximum(off2.max(axis=1), 0.0))


def _within(path: np.ndarray, i: int, ends: np.ndarray, tolerance: float) -> np.ndarray:
    """``_max_deviation(path, i, ends) <= tolerance``, sooner, by runs of :data:`_RUN`
    samples: the distance to a chord is convex, so a run's samples lie no farther from it
    than the farther of the run's first and last sample plus their largest distance from
    the segment joining those two. A run whose two ends lie beyond the tolerance (plus
    :data:`_SLACK`) fails its chords at once, a run whose bound lies within it (less the
    slack) passes, and only the other runs and the samples no whole run holds are
    measured one by one."""
    count = ends[-1] - i - 1
    if count <= 4 * _RUN:
        return _max_deviation(path, i, ends) <= tolerance
    inner = path[i + 1 : ends[-1]] - path[i]
    chords = path[ends] - path[i]
    runs = count // _RUN
    whole = inner[: runs * _RUN].reshape(runs, _RUN, 3)
    first, last = whole[:, 0], whole[:, -1]
    span = last - first
    span2 = np.maximum(np.einsum("ij,ij->i", span, span), 1e-300)
    rel = whole - first[:, None, :]
    u = np.clip(np.einsum("rkj,rj->rk", rel, span) / span2[:, None], 0.0, 1.0)
    spread = np.sqrt(np.maximum(np.einsum("rkj,rkj->rk", rel, rel) - 2.0 * u * np.einsum(
        "rkj,rj->rk", rel, span) + u * u * span2[:, None], 0.0)).max(axis=1)
    reach = np.maximum(_distances(chords, first), _distances(chords, last))  # (B, R)
    start = i + 1 + np.arange(runs) * _RUN  # each run's first sample
    inside = (start + _RUN)[None, :] <= ends[:, None]
    ok = ~(inside & (reach > tolerance + _SLACK)).any(axis=1)
    settled = inside & (reach + spread[None, :] <= tolerance - _SLACK)
    b_run, r_run = np.nonzero(~settled & ok[:, None] & (start[None, :] < ends[:, None]))
    b_idx = np.repeat(b_run, _RUN)
    s_idx = (r_run[:, None] * _RUN + np.arange(_RUN)[None, :]).ravel()
    tail = np.arange(runs * _RUN, count)
    b_open = np.flatnonzero(ok)
    b_idx = np.concatenate([b_idx, np.repeat(b_open, len(tail))])
    s_idx = np.concatenate([s_idx, np.tile(tail, len(b_open))])
    keep = s_idx < ends[b_idx] - i - 1
    b_idx, s_idx = b_idx[keep], s_idx[keep]
    if len(b_idx):
        c, p = chords[b_idx], inner[s_idx]
        along = np.einsum("ij,ij->i", c, p)
        chord2 = np.maximum(np.einsum("ij,ij->i", c, c), 1e-300)
        t = np.clip(along / chord2, 0.0, 1.0)
        off2 = np.einsum("ij,ij->i", p, p) - 2.0 * t * along + t * t * chord2
        worst = np.zeros(len(ends))
        np.maximum.at(worst, b_idx, off2)
        ok &= np.sqrt(np.maximum(worst, 0.0)) <= tolerance
    return ok


def _distances(chords: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(B, R) distances (m) of ``points`` (R, 3) to the chords from 0 to ``chords`` (B, 3)."""
    along = chords @ points.T
    chord2 = np.maximum((chords**2).sum(axis=1), 1e-300)[:, None]
    t = np.clip(along / chord2, 0.0, 1.0)
    return np.sqrt(np.maximum((points**2).sum(axis=1)[None, :] - 2.0 * t * along
                              + t * t * chord2, 0.0))


def _clear(a: np.ndarray, ends: np.ndarray, scenario: Scenario, margin: float) -> np.ndarray:
    """Whether each chord ``a -> ends[k]`` clears every zone by clearance + margin.

    The chords lie in the bounding box of ``a`` and ``ends``; a zone farther than its
    reach from that box cannot touch any of them and is not measured.
    """
    if scenario.nfz_count == 0 or len(ends) == 0:
        return np.ones(len(ends), dtype=bool)
    reach = scenario.clearance + margin
    low, high = np.minimum(a, ends.min(axis=0)), np.maximum(a, ends.max(axis=0))
    zone_low, zone_high = scenario.zones.boxes()  # boxes hold the solids
    gap = np.maximum(low - zone_high, 0.0) + np.maximum(zone_low - high, 0.0)
    near = np.einsum("ij,ij->i", gap, gap) < reach**2 * (1 + 1e-9) + 1e-9
    if not near.any():
        return np.ones(len(ends), dtype=bool)
    starts = np.broadcast_to(a, ends.shape)
    return np.all(scenario.zones.take(near).clearance(starts, ends) >= reach, axis=1)


def _keeps_band(a: np.ndarray, ends: np.ndarray, scenario: Scenario, margin: float
                ) -> np.ndarray:
    """Whether each chord ``a -> ends[k]`` keeps the terrain band (footprint widened by
    clearance + margin; the climb over the start and descent over the goal exempt)."""
    starts = np.broadcast_to(a, ends.shape)
    band = scenario.terrain.judge(starts, ends, scenario.clearance + margin)
    return ~(band.low | band.high)


def _inside(points: np.ndarray, scenario: Scenario) -> np.ndarray:
    low = np.all(points >= scenario.bounds_min - _BOUNDS_SLACK, axis=1)
    return low & np.all(points <= scenario.bounds_max + _BOUNDS_SLACK, axis=1)
