"""Terrain in plan pictures: contour shading under the top view, and the vertical profile
(ground, the min/max AGL band, the path) against the distance flown in plan view.

Heights are metres AMSL; the ground drawn is the DEM's bilinear surface (for the eye:
the planner and the checks judge the conservative envelope instead).
"""

from __future__ import annotations

from typing import Any

import numpy as np

SHADE_POINTS = 160  # ground samples along each side of the top view
PROFILE_SPACING = 5.0  # m between ground samples along the path


def draw_contours(ax: Any, result) -> None:
    """Shade the ground of the bounds' plan view with filled contours and a colour bar."""
    s = result.scenario
    model = s.terrain.model
    x = np.linspace(s.bounds_min[0], s.bounds_max[0], SHADE_POINTS)
    y = np.linspace(s.bounds_min[1], s.bounds_max[1], SHADE_POINTS)
    grid = np.array(np.meshgrid(x, y)).reshape(2, -1).T
    ground = model.ground(grid).reshape(len(y), len(x))
    if not np.isfinite(ground).any():
        return
    shade = ax.contourf(x, y, np.ma.masked_invalid(ground), levels=14, cmap="terrain",
                        alpha=0.55, zorder=0)
    ax.contour(x, y, np.ma.masked_invalid(ground), levels=shade.levels, colors="0.35",
               linewidths=0.3, zorder=0)
    ax.figure.colorbar(shade, ax=ax, shrink=0.8, label="ground (m AMSL)")


def draw_profile(ax: Any, result) -> None:
    """Ground, the band above it and the path's height (m AMSL) against the distance flown
    in plan view (m)."""
    s = result.scenario
    setting = s.terrain
    model = setting.model
    path = result.path
    flown = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    dense = np.arange(0.0, flown[-1] + PROFILE_SPACING, PROFILE_SPACING).clip(max=flown[-1])
    xy = np.column_stack([np.interp(dense, flown, path[:, 0]), np.interp(dense, flown, path[:, 1])])
    ground = model.ground(xy)
    ax.fill_between(dense, np.nanmin(ground) - 20.0, ground, color="tab:brown", alpha=0.45,
                    lw=0, label="ground (DEM)")
    if setting.max_agl is not None:
        ax.fill_between(dense, ground + setting.min_agl, ground + setting.max_agl,
                        color="tab:green", alpha=0.2, lw=0, label=f"band {setting.band_note()}")
    else:
        ax.plot(dense, ground + setting.min_agl, "g--", lw=1,
                label=f"min AGL {setting.min_agl:g} m")
    ax.plot(flown, model.amsl(path), "b-", lw=1.5, label="path")
    ax.set_xlabel("distance flown in plan view (m)")
    ax.set_ylabel("height (m AMSL)")
    ax.legend(loc="upper right", fontsize="small")
