"""A flown track's height above the ground: lowest and highest, when and where.

The airborne window of the track (:func:`uavplan.flight.judge.check_track`) is judged
segment by segment against the conservative envelope of the scenario's terrain
(:meth:`uavplan.world.terrain.Terrain.segments`, footprint = the track itself): the
lowest a segment can be above the highest post of every cell it touches, the highest
above the lowest. The climb at the start and the descent at the end are not bound by
min_agl: the samples of the window's first and last stretch that stay within
:data:`SPOT` m (plan view) of where the window begins (ends) are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError

SPOT = 5.0  # m in plan view: the climb and the landing descent stay this near their spot


@dataclass(frozen=True)
class TrackAgl:
    """Extremes of the judged segments' height above ground (m), times (s), positions."""

    min_agl: float
    min_time: float
    min_at: np.ndarray  # (3,) local ENU m
    max_agl: float
    max_time: float
    max_at: np.ndarray
    judged: tuple[float, float]  # s: first and last judged time
    band: str  # e.g. "30..120 m above ground"
    problems: list[str]

    def lines(self) -> list[str]:
        return [f"terrain: min AGL {self.min_agl:.2f} m at t={self.min_time:.1f} s"
                f" {_fmt(self.min_at)}, max AGL {self.max_agl:.2f} m at t={self.max_time:.1f} s"
                f" {_fmt(self.max_at)} (t={self.judged[0]:.1f}..{self.judged[1]:.1f} s judged,"
                f" climb and descent left out); band {self.band}"]


def track_agl(report, scenario) -> TrackAgl | None:
    """The AGL verdict on ``report``'s airborne window, None when nothing is judged.
    Unknown ground under the judged track is bad input (exit 2), naming where."""
    setting = scenario.terrain
    if report.airborne is None:
        return None
    p = report.points[report.airborne]
    t = report.track.time[report.airborne]
    if len(p) < 2:
        return None
    away_start = np.hypot(*(p[:, :2] - p[0, :2]).T) > SPOT
    away_end = np.hypot(*(p[:, :2] - p[-1, :2]).T) > SPOT
    if not away_start.any() or not away_end.any():
        return None
    first = int(np.argmax(away_start)) - 1
    last = len(p) - int(np.argmax(away_end[::-1]))
    first, last = max(first, 0), min(last, len(p) - 1)
    if last <= first:
        return None
    a, b = p[first:last], p[first + 1:last + 1]
    legs = setting.model.segments(a, b, 0.0)
    unknown = np.flatnonzero(np.isnan(legs.min_agl))
    if len(unknown):
        k = int(unknown[0])
        lat, lon = setting.model.latlon(a[k][None])
        raise InputError(f"the track at t={t[first + k]:.1f} s ({lat[0]:.5f} N {lon[0]:.5f} E)"
                         " is over unknown ground: no elevation file covers it, or a void")
    low, high = int(np.argmin(legs.min_agl)), int(np.argmax(legs.max_agl))
    problems = []
    if legs.min_agl[low] < setting.min_agl:
        problems.append(f"the track went down to {legs.min_agl[low]:.2f} m above the ground at"
                        f" t={t[first + low]:.1f} s {_fmt(legs.low_at[low])}, below min_agl"
                        f" {setting.min_agl:g} m")
    if setting.max_agl is not None and legs.max_agl[high] > setting.max_agl:
        problems.append(f"the track rose to {legs.max_agl[high]:.2f} m above the ground at"
                        f" t={t[first + high]:.1f} s {_fmt(legs.high_at[high])}, above max_agl"
                        f" {setting.max_agl:g} m")
    return TrackAgl(float(legs.min_agl[low]), float(t[first + low]), legs.low_at[low],
                    float(legs.max_agl[high]), float(t[first + high]), legs.high_at[high],
                    (float(t[first]), float(t[last])), setting.band_note(), problems)


def _fmt(p) -> str:
    return "[" + ", ".join(f"{x:.1f}" for x in p) + "]"
