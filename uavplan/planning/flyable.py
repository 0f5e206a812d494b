"""What an exported mission flies, in the scenario's local frame: the planner and the
exporter decide feasibility on the same geometry.

* **Margin.** Mission items round positions to 1e-7 degree and altitudes; a straight
  leg between rounded points moves by less than :data:`ROUNDING_MARGIN`. The exporter
  keeps every chord that much clear of the clearance, so the planner calls a path
  feasible only when its polyline (exact segment distances) does too.
* **The vertical legs.** A multirotor climbs from home to its takeoff altitude and
  descends when it lands along the geodetic vertical (fixed latitude and longitude),
  which in the local frame (:mod:`uavplan.world.geodesy`) is the vertical at fixed x, y, at
  any distance from the origin. **Home** — the start's ground point — is
  (start.x, start.y, 0): on the ground z = 0 (altitude ``origin.alt``) under the
  start. The takeoff item, at the start's latitude and longitude, climbs exactly the
  column judged here. The landing descends at the goal to the height of home
  (relative altitude 0, z = 0). With terrain both are on the DEM ground instead: home
  at (start.x, start.y) on the ground under the start, the descent down to the ground
  under the goal.

:func:`check_columns` refuses, before any planning, a scenario whose climb or landing
descent passes too close to a zone: no path could make its mission safe.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..world.scenario import Scenario

ROUNDING_MARGIN = 0.02  # m: 1e-7 degree is <= 1.1 cm; rounding moves a point <= 0.8 cm
_NUMERIC_SLACK = 1e-6  # m: the planner asks this much more than the exporter's test


class BlockedColumnError(InputError):
    """A zone sits on the climb above the start or the landing descent at the goal."""


def home_point(scenario: Scenario) -> np.ndarray:
    """Home in local metres: the ground under the start, (start.x, start.y, 0); with
    terrain, the DEM ground under the start, (start.x, start.y, start_ground - origin.alt)."""
    return np.array([scenario.start[0], scenario.start[1], _ground_z(scenario, "start")])


def _ground_z(scenario: Scenario, end: str) -> float:
    """Local z (m) of the ground under the start or goal: 0, or the DEM's with terrain."""
    if scenario.terrain is None:
        return 0.0
    ground = scenario.terrain.start_ground if end == "start" else scenario.terrain.goal_ground
    return float(ground) - scenario.origin.alt


def climb_column(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The takeoff climb (bottom, top), local m: home straight up to the start."""
    return home_point(scenario), scenario.start.astype(float)


def landing_column(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The landing descent (top, bottom), local m: the goal straight down to z = 0 (with
    terrain: to the DEM ground under the goal)."""
    goal = scenario.goal.astype(float)
    return goal, np.array([goal[0], goal[1], _ground_z(scenario, "goal")])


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
