"""Routes over an altitude profile: the shortest plan-view track among the discs the
zones show to the altitudes the profile can have there, lifted onto the profile.

A profile gives the altitude as a function of the distance ``s`` flown in plan view
(local ENU metres):

* **straight** (``cruise`` None): from the start's altitude to the goal's, linear in
  ``s`` — altitudes within ``[min, max]`` of the two everywhere;
* **cruise** at ``h`` (at or above start and goal): ``min(h, z_start + k s,
  z_goal + k (L - s))``, climbing and descending at slope ``k`` (:data:`CLIMB_SLOPE`,
  or :data:`STEEP_SLOPE` to top zones close to start or goal).

A track point ``p`` has ``s >= |p - start|`` and ``L - s >= |p - goal|`` (plan view), so
within ``c`` of a zone's widest footprint the profile is never lower than ``min(h,
z_start + k (d_start - c), z_goal + k (d_goal - c))`` (``d``: plan-view distances to
that footprint, :meth:`uavplan.planning.columns.Columns.gaps`) nor higher than ``h``: the zone
is seen as the disc (or polygon) for that band of altitudes
(:meth:`uavplan.planning.columns.Columns.discs`), exact for spheres, cylinders and small
prisms, conservative for large prisms. Any plan-view track that keeps out of those discs, lifted
onto the profile, keeps the clearance; its 3D length grows with its plan-view length,
so the shortest track (:func:`uavplan.planning.exact.corridor_route`) gives the profile's
shortest route. Each leg of the lifted polyline is straight in 3D because a vertex is
put wherever the profile bends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .exact import corridor_route

CLIMB_SLOPE = 0.25  # m of climb (or descent) per m flown in plan view (14 degrees)
STEEP_SLOPE = 1.0  # the steep variant of each cruise level (45 degrees)
LEVELS = 4  # cruise altitudes tried besides the straight profile (see :func:`cruise_levels`)


@dataclass(frozen=True)
class CruiseRoute:
    """A route over one profile (local ENU m)."""

    points: np.ndarray | None  # (n, 3) polyline from start to goal; None: no track found
    length: float  # m, 3D length of the polyline (inf without one)
    cruise: float | None  # m, cruise altitude; None: the straight profile
    proven: bool  # the track is the shortest for this profile's discs (or none exists)
    discs: int  # discs in the last corridor searched


def cruise_route(scenario, columns, clearance: float, cruise: float | None = None,
                 max_discs: float = math.inf, max_misses: float = math.inf,
                 max_bulge: float = 0.01, slope: float = CLIMB_SLOPE,
                 budget=None) -> CruiseRoute:
    """The shortest route over the profile ``cruise`` keeping ``clearance`` m (plan
    view and height) from every zone of ``columns``, climbing and descending at
    ``slope`` (m per m in plan view); its ``points`` are None when the
    corridor search finds no track (:func:`uavplan.planning.exact.corridor_route` for
    ``max_discs``, ``max_misses`` and ``budget``)."""
    start, goal = scenario.start.astype(float), scenario.goal.astype(float)
    low, high = _band(start, goal, columns, clearance, cruise, slope)
    centers, radii, polygons = columns.discs(clearance, low, high)
    bmin, bmax = scenario.bounds_min, scenario.bounds_max
    walls = [[1.0, 0.0, bmax[0]], [-1.0, 0.0, -bmin[0]], [0.0, 1.0, bmax[1]],
             [0.0, -1.0, -bmin[1]]]
    found = corridor_route(start[:2], goal[:2], centers, radii, walls, max_discs, max_misses,
                           polygons, budget)
    if found.route is None:
        return CruiseRoute(None, math.inf, cruise, found.proven, found.discs)
    track = found.route.polyline(max_bulge=max_bulge)
    points = _lift(track, start, goal, cruise, slope)
    np.clip(points, bmin, bmax, out=points)
    points[0], points[-1] = start, goal
    length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    return CruiseRoute(points, length, cruise, found.proven, found.discs)


def cruise_levels(scenario, columns, clearance: float, count: int = LEVELS) -> list[float]:
    """Cruise altitudes (m) worth trying: the higher end's altitude, the top of the
    bounds, and between them levels just above the zones' tops (their quantiles)."""
    lowest = float(max(scenario.start[2], scenario.goal[2]))
    top = float(scenario.bounds_max[2])
    if top <= lowest:
        return []
    tops = np.concatenate([columns.sphere_centers[:, 2] + columns.sphere_radii,
                           columns.ceilings]) + clearance
    tops = tops[(tops > lowest) & (tops < top)]
    inner = (np.quantile(tops, np.linspace(0.0, 1.0, count)[1:-1]).tolist()
             if len(tops) and count > 2 else [])
    return sorted({lowest, top, *(min(top, t) for t in inner)})


def _band(start, goal, columns, clearance: float, cruise: float | None, slope: float):
    """Lowest and highest altitude (m) the profile can have over each zone's disc."""
    if cruise is None:
        return min(start[2], goal[2]), max(start[2], goal[2])
    from_start = np.maximum(columns.gaps(start) - clearance, 0.0)
    from_goal = np.maximum(columns.gaps(goal) - clearance, 0.0)
    low = np.minimum(cruise, np.minimum(start[2] + slope * from_start,
                                        goal[2] + slope * from_goal))
    return low, cruise


def _lift(track: np.ndarray, start, goal, cruise: float | None, slope: float) -> np.ndarray:
    """The plan-view polyline ``track`` (n, 2) with altitudes from the profile, and a
    vertex added wherever the profile bends."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(track, axis=0), axis=1))])
    total = float(s[-1])
    if cruise is None:
        z = start[2] + (goal[2] - start[2]) * (s / total if total > 0 else 0.0 * s)
        return np.column_stack([track, z])
    k = slope
    top = (cruise - start[2]) / k, total - (cruise - goal[2]) / k
    bends = [top[0], top[1]] if top[0] <= top[1] else [(goal[2] - start[2] + k * total) / (2 * k)]
    bends = [b for b in bends if 0.0 < b < total]
    where = np.union1d(s, bends)
    xy = np.column_stack([np.interp(where, s, track[:, 0]), np.interp(where, s, track[:, 1])])
    z = np.minimum(cruise, np.minimum(start[2] + k * where, goal[2] + k * (total - where)))
    return np.column_stack([xy, z])
