"""What an exported mission flies, in the scenario's local frame: the planner and the
exporter decide feasibility on the same geometry.

* **Margin.** Mission items round positions to 1e-7 degree and altitudes; a straight
  leg between rounded points moves by less than :data:`ROUNDING_MARGIN`. The exporter
  keeps every chord that much clear of the clearance, so the planner calls a path
  feasible only when its polyline (exact segment distances) does too.
* **The vertical legs.** A multirotor climbs from home to its takeoff altitude and
  descends when it lands along the geodetic vertical (fixed latitude and longitude).
  The local frame is the plane tangent to WGS84 at the origin, so that vertical
  tilts from the local z axis by the angle between the two normals: about 1 mrad per
  6.4 km from the origin (0.9 m over a 140 m climb 40 km out). **Home** — the start's
  ground point — is where the geodetic vertical through the start meets the local
  ground plane z = 0; the takeoff item, at the start's latitude and longitude, then
  climbs exactly along the column judged here, however far from the origin.
  The landing descends along the geodetic vertical through the goal to the height of
  home (relative altitude 0).

:func:`check_columns` refuses, before any planning, a scenario whose climb or landing
descent passes too close to a zone: no path could make its mission safe.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError
from ..world.scenario import Scenario

ROUNDING_MARGIN = 0.02  # m: 1e-7 degree is <= 1.1 cm; rounding moves a point <= 0.8 cm
_NUMERIC_SLACK = 1e-6  # m: the planner asks this much more than the exporter's test


class BlockedColumnError(InputError):
    """A zone sits on the climb above the start or the landing descent at the goal."""


def geodetic_up(points: np.ndarray, scenario: Scenario) -> np.ndarray:
    """Unit vectors (N, 3), local ENU, of the geodetic vertical at local ``points`` (N, 3)."""
    from ..world.geodesy import local2geodetic

    geo = local2geodetic(points, scenario.origin)
    lat, lon = np.radians(geo[:, 0]), np.radians(geo[:, 1])
    normal = np.column_stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
    lat0, lon0 = math.radians(scenario.origin.lat), math.radians(scenario.origin.lon)
    east = [-math.sin(lon0), math.cos(lon0), 0.0]
    north = [-math.sin(lat0) * math.cos(lon0), -math.sin(lat0) * math.sin(lon0), math.cos(lat0)]
    up = [math.cos(lat0) * math.cos(lon0), math.cos(lat0) * math.sin(lon0), math.sin(lat0)]
    return normal @ np.array([east, north, up]).T


def home_point(scenario: Scenario) -> np.ndarray:
    """Home in local ENU metres: the geodetic vertical through the start at z = 0.

    Within a few kilometres of the origin this is (start.x, start.y, 0) to a
    millimetre; 40 km out it is 0.9 m from it for a 140 m high start. With terrain,
    home is on the DEM ground under the start instead (its height above that ground
    measured along the vertical).
    """
    start = scenario.start
    up = geodetic_up(start[None], scenario)[0]
    if scenario.terrain is not None:
        return start - _height_above(start, scenario.terrain.start_ground, scenario) * up
    return start - (start[2] / up[2]) * up


def _height_above(point: np.ndarray, ground: float, scenario: Scenario) -> float:
    """How far (m) local ``point`` is above the height ``ground`` m AMSL."""
    from ..world.geodesy import local2geodetic

    return float(local2geodetic(point[None], scenario.origin)[0, 2]) - ground


def climb_column(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The takeoff climb (bottom, top), local ENU m: home straight up to the start."""
    return home_point(scenario), scenario.start.astype(float)


def landing_column(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The landing descent (top, bottom), local ENU m: the goal down to home's height
    (with terrain: down to the DEM ground under the goal)."""
    from ..world.geodesy import local2geodetic

    if scenario.terrain is not None:
        goal = scenario.goal.astype(float)
        drop = _height_above(goal, scenario.terrain.goal_ground, scenario)
        return goal, goal - drop * geodetic_up(goal[None], scenario)[0]
    geo = local2geodetic(np.vstack([home_point(scenario), scenario.goal]), scenario.origin)
    goal = scenario.goal.astype(float)
    drop = geo[1, 2] - geo[0, 2]  # geodetic height of the goal above home
    return goal, goal - drop * geodetic_up(goal[None], scenario)[0]


def check_columns(scenario: Scenario, climb: bool = True, landing: bool = True) -> None:
    """Raise :class:`BlockedColumnError` (exit 2) when the climb from home to the start
    (with ``climb``) or the descent at the goal (with ``landing``) clears a zone by less
    than the clearance plus :data:`ROUNDING_MARGIN`. Every mission climbs; ``--end land``
    descends.
    """
    if scenario.nfz_count == 0:
        return
    legs = []
    if climb:
        legs.append(("the climb from the ground to the start", *climb_column(scenario)))
    if landing:
        legs.append(("the landing descent at the goal", *landing_column(scenario)))
    need = scenario.clearance + ROUNDING_MARGIN
    for name, a, b in legs:
        gap = scenario.zones.clearance(a[None], b[None])[0]
        zone = int(np.argmin(gap))
        if gap[zone] < need + _NUMERIC_SLACK:
            column = a if a[2] < b[2] else b
            raise BlockedColumnError(
                f"{scenario.source}: {scenario.zone_label(zone)} blocks {name} at"
                f" ({column[0]:.1f}, {column[1]:.1f}): the vertical from z = {min(a[2], b[2]):.1f}"
                f" to {max(a[2], b[2]):.1f} m {_how_close(float(gap[zone]))},"
                f" {scenario.clearance:g} m + {ROUNDING_MARGIN:g} m rounding margin needed;"
                " move the start or goal, or the zone"
            )


def _how_close(gap: float) -> str:
    return f"passes {gap:.2f} m from its surface" if gap >= 0 else f"goes {-gap:.2f} m into it"


def required_clearance(scenario: Scenario) -> float:
    """The clearance (m) a planned polyline must keep for its mission to pass every check."""
    return scenario.clearance + ROUNDING_MARGIN + _NUMERIC_SLACK
