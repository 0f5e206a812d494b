"""Pictures of a plan: top view with the NFZ footprints, and the altitude profile.

matplotlib is an optional extra (``pip install uavplan[plot]``); it is imported
only when a picture is asked for.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.errors import InputError
from ..core.fileio import write_atomic

if TYPE_CHECKING:  # planner imports scipy: not at CLI start-up
    from ..planning.planner import PlanResult


def pyplot() -> Any:
    """matplotlib.pyplot on the non-interactive Agg backend, or a clear InputError."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InputError("plots need matplotlib: pip install 'uavplan[plot]'") from None
    return plt


def draw_top_view(ax: Any, result: PlanResult) -> None:
    """Path, handles, start, goal and NFZ footprints (a sphere's widest section, a
    cylinder's circle, a prism's polygon) with the clearance dotted, in x/y, m."""
    s = result.scenario
    for kind, outline in zip(s.zones.kind, s.zones.outlines(), strict=True):
        ax.add_patch(_polygon(outline, alpha=0.35 if kind == "sphere" else 0.5))
    for shape in (s.zones.spheres, s.zones.cylinders):
        for center, radius in zip(shape.centers, shape.radii, strict=True):
            if s.clearance:
                ax.add_patch(_circle(center[:2], radius + s.clearance, fill=False, ls=":"))
    if s.clearance:
        for outline in s.zones.prisms.outlines():
            ax.add_patch(_polygon(_offset(outline, s.clearance), fill=False, ls=":"))
    ax.plot(result.path[:, 0], result.path[:, 1], "b-", lw=1.5, label=f"{result.algorithm} path")
    ax.plot(result.handles[:, 0], result.handles[:, 1], "k+", label="handles")
    ax.plot(*s.start[:2], "go", label="start")
    ax.plot(*s.goal[:2], "r*", ms=10, label="goal")
    ax.set_xlim(s.bounds_min[0], s.bounds_max[0])
    ax.set_ylim(s.bounds_min[1], s.bounds_max[1])
    ax.set_aspect("equal")
    ax.set_xlabel("east x (m)")
    ax.set_ylabel("north y (m)")
    ax.legend(loc="upper left", fontsize="small")


def draw_profile(ax: Any, result: PlanResult) -> None:
    """Altitude (m, local z) against distance flown (m), with the bounds' floor and ceiling."""
    s = result.scenario
    flown = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(result.path, axis=0), axis=1))])
    ax.plot(flown, result.path[:, 2], "b-")
    ax.axhline(s.bounds_min[2], color="0.5", ls="--")
    ax.axhline(s.bounds_max[2], color="0.5", ls="--")
    _draw_zone_heights(ax, result, flown)
    ax.set_xlabel("distance flown (m)")
    ax.set_ylabel("altitude z (m)")


def save_plan_figure(result: PlanResult, path: str | Path) -> None:
    """Write a PNG of ``result``: top view, and the altitude profile unless planar."""
    plt = pyplot()
    planar = result.scenario.planar
    fig, axes = plt.subplots(
        1 if planar else 2, 1, figsize=(7, 7 if planar else 9),
        gridspec_kw=None if planar else {"height_ratios": [3, 1]}, squeeze=False,
    )
    terrain = result.scenario.terrain is not None
    if terrain:
        from .terrain_plot import draw_contours

        draw_contours(axes[0, 0], result)
    draw_top_view(axes[0, 0], result)
    axes[0, 0].set_title(
        f"{result.scenario.name}: {result.length:.1f} m,"
        f" min clearance {result.min_clearance:.2f} m"
    )
    if terrain:
        from .terrain_plot import draw_profile as draw_ground_profile

        draw_ground_profile(axes[1, 0], result)
    elif not planar:
        draw_profile(axes[1, 0], result)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, buffer.getvalue())


def _circle(center: np.ndarray, radius: float, **style: Any) -> Any:
    from matplotlib.patches import Circle

    return Circle(tuple(center), radius, color="tab:red", **style)


def _polygon(outline: np.ndarray, **style: Any) -> Any:
    from matplotlib.patches import Polygon

    return Polygon(np.asarray(outline), closed=True, color="tab:red", **style)


def _offset(outline: np.ndarray, distance: float) -> np.ndarray:
    """The polygon grown by ``distance`` (m): shapely's buffer (round joins) when it is
    installed, else the outline itself."""
    try:
        import shapely
    except ImportError:
        return outline
    grown = shapely.Polygon(outline).buffer(distance)
    return np.asarray(grown.exterior.coords)


def _draw_zone_heights(ax: Any, result: PlanResult, flown: np.ndarray) -> None:
    """Shade, along the distance flown, the heights of every zone the path passes over or
    under (its floor to its ceiling, clipped to the plot)."""
    zones = result.scenario.zones
    path = result.path
    if zones.count == 0 or len(path) < 2:
        return
    gap = zones.footprint_gap(path[:-1], path[1:])  # (segments, zones)
    limits = zones.limits()
    top = float(result.scenario.bounds_max[2]) + 10.0
    for zone in np.flatnonzero((gap < 0).any(axis=0)):
        over = gap[:, zone] < 0
        low, high = limits[zone, 0], min(limits[zone, 1], top)
        ax.fill_between(flown[1:], low, high, where=over, color="tab:red", alpha=0.25,
                        step="pre", lw=0)
