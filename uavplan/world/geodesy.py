"""Local metres <-> WGS84 geodetic coordinates, by pymap3d.

The local frame is the scenario's, x east, y north, z up, metres about ``origin``:

* **z** is the height above the origin's level surface: a point's geodetic altitude
  minus ``origin.alt``. A zone's AMSL limit, a mission item's altitude and a logged
  altitude are therefore compared on one scale at any distance: z = 72 m is 560 m AMSL
  for an origin at 488 m, 10 m or 10 km from the origin alike. (A plane tangent at the
  origin would not do: at d metres out it lies d²/2R above the level surface, 2 m at
  5 km, 5 m at 8 km, and an AMSL floor would sit that much off.)
* **x, y** are the plan-view position: the east and north ENU coordinates
  (``pymap3d.geodetic2enu``, tangent at the origin) of the point's foot on that
  level surface, the point at the same latitude and longitude and altitude
  ``origin.alt``. A geodetic vertical (fixed latitude and longitude, the line a
  multirotor climbs and lands on and a zone's walls stand on) is a local vertical
  (fixed x, y), and a level leg (fixed altitude, as autopilots fly between two items
  at one altitude) is a level local segment (fixed z), however far out.

Metric: plan-view distances are the tangent plane's projection of the ground's,
shorter by at most a factor cos(d/R) (radially; 1 - 2e-5 at 40 km, 1 - 5e-4 at
200 km), and at height z the ground's scale grows by (R + z)/R: a clearance kept in
local metres is kept in the air above the origin's level (below it, within 1e-4 of
itself at 600 m down).

Heights are used as given (AMSL, as zone files, autopilots and logs state them):
z = altitude - origin.alt is plain arithmetic, never an ellipsoidal conversion, so
the geoid does not enter. pymap3d only places the foot in plan view, treating
``origin.alt`` as an ellipsoidal height: one fixed map (latitude, longitude) -> (x, y)
that zones, missions and logs all go through alike.
The bounds may reach :data:`uavplan.world.scenario.MAX_RANGE` (200 km) from the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d


@dataclass(frozen=True)
class Origin:
    """Geodetic origin of the local frame: WGS84 degrees, altitude metres AMSL."""

    lat: float
    lon: float
    alt: float


_FOOT_TOLERANCE = 1e-7  # m: how close to the level surface the foot is found
_FOOT_ITERATIONS = 8  # the height error shrinks ~ (d/R)^2 a step: 2-3 steps suffice


def geodetic2local(coords: np.ndarray, origin: Origin) -> np.ndarray:
    """(N, 3) of latitude deg, longitude deg, altitude m -> local points (N, 3) m."""
    coords = np.atleast_2d(np.asarray(coords, dtype=float))
    level = np.full(len(coords), float(origin.alt))
    east, north, _ = pymap3d.geodetic2enu(
        coords[:, 0], coords[:, 1], level, origin.lat, origin.lon, origin.alt
    )
    return np.column_stack([east, north, coords[:, 2] - origin.alt])


def local2geodetic(points: np.ndarray, origin: Origin) -> np.ndarray:
    """Local points (N, 3) m -> (N, 3) of latitude deg, longitude deg, altitude m.

    The foot of (x, y) is where the tangent plane's normal through (x, y, 0) meets the
    level surface: found by stepping along that normal by the height still missing.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    x, y = points[:, 0], points[:, 1]
    up = np.zeros(len(points))  # the foot's ENU up coordinate (below the tangent plane)
    for _ in range(_FOOT_ITERATIONS):
        lat, lon, alt = pymap3d.enu2geodetic(x, y, up, origin.lat, origin.lon, origin.alt)
        miss = np.asarray(alt, dtype=float) - origin.alt
        if not np.any(np.abs(miss) > _FOOT_TOLERANCE):
            break
        up = up - miss
    return np.column_stack([lat, lon, origin.alt + points[:, 2]])
