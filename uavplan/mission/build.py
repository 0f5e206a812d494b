"""Turn a planned path (local ENU metres) into mission items an autopilot flies.

Conventions:

* **Home** is the start's ground point, local ``(start.x, start.y, 0)``
  (:func:`uavplan.planning.flyable.home_point`): the start's latitude and longitude at the
  altitude ``origin.alt`` (:mod:`uavplan.world.geodesy`); with terrain, on the DEM
  ground under the start. The takeoff item, at the same latitude and longitude, then
  sits exactly above home.
* **Altitudes** are ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``: metres above home, so
  an item's ``z`` is its geodetic altitude minus ``Home.alt``, which is local z (to
  the centimetre ``Home.alt`` is rounded to) at any distance from the origin. The
  vehicle measures relative altitude from where it arms: arm at the planned home, or
  every altitude shifts by the difference. ``--altitude-frame amsl`` writes the
  waypoints in ``MAV_FRAME_GLOBAL_INT`` (AMSL), ``terrain`` in
  ``MAV_FRAME_GLOBAL_TERRAIN_ALT_INT`` (above the DEM ground under each). In every
  frame an altitude of 0.00 is written 0.01 (ArduPilot reads 0 as "keep altitude").
* The vehicle **takes off** straight up at home to the start's altitude, then flies
  straight legs start -> waypoint 1 -> ... -> goal, then the end action.
* Coordinates are rounded to 1e-7 degree (int32 ``x``/``y``) and altitudes to
  1 cm, the resolution ArduPilot stores (so the legs judged are the legs it keeps);
  the reduction keeps ``QUANTISATION_MARGIN`` extra clearance for that.
* The first item has ``current = 1``, as QGroundControl and MAVSDK send it.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError
from ..planning.flyable import ROUNDING_MARGIN, home_point
from ..world.geodesy import local2geodetic
from ..world.scenario import Scenario
from .item import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    MAV_FRAME_MISSION,
    MissionItem,
    deg_to_e7,
)
from .model import Home, Mission
from .reduce import reduce_path
from .safety import MIN_TAKEOFF
from .settings import ALTITUDE_FRAMES, END_ACTIONS, FIRMWARES, ExportSettings

QUANTISATION_MARGIN = ROUNDING_MARGIN  # m, 0.02: the planner's feasibility uses the same
_TAKEOFF_RULES = {"ardupilot": "ArduCopter takes off to at least 1 m",
                  "px4": "PX4 takes off to at least MIS_TAKEOFF_ALT (default 2.5 m)"}
_SPEED_TYPE_GROUND = 1.0  # DO_CHANGE_SPEED param1
_THROTTLE_UNCHANGED = -1.0  # DO_CHANGE_SPEED param3


def build_mission(path: np.ndarray, scenario: Scenario, settings: ExportSettings) -> Mission:
    """Mission items for ``path`` (n, 3) local ENU, start first and goal last.

    Raises :class:`InputError` for settings the mission cannot meet (too many
    items, start on the ground) and :class:`UnsafeMissionError` when the path
    itself cannot be flown as straight legs.
    """
    _check_settings(settings)
    _check_frame(settings, scenario)
    if scenario.terrain is not None and scenario.terrain.start_agl <= 0.0:
        raise InputError(
            f"{scenario.source}: start: {scenario.terrain.start_agl:g} m above the ground is on"
            " the ground; a mission needs a takeoff height above home (z > 0)"
        )
    if scenario.terrain is None and scenario.start[2] <= 0.0:
        raise InputError(
            f"{scenario.source}: start: z = {scenario.start[2]:g} m is on the ground;"
            " a mission needs a takeoff altitude above home (z > 0)"
        )
    least = MIN_TAKEOFF[settings.firmware]
    if scenario.terrain is not None and scenario.terrain.start_agl < least:
        raise InputError(
            f"{scenario.source}: start: {scenario.terrain.start_agl:g} m above the ground, but"
            f" {_TAKEOFF_RULES[settings.firmware]}: raise the start to >= {least:g} m above it"
        )
    if scenario.terrain is None and scenario.start[2] < least:
        raise InputError(
            f"{scenario.source}: start: z = {scenario.start[2]:g} m, but"
            f" {_TAKEOFF_RULES[settings.firmware]}: raise the start to z >= {least:g} m"
        )
    kept = reduce_path(path, scenario, settings.tolerance, QUANTISATION_MARGIN)
    points = np.vstack([home_point(scenario), path[kept]])  # home, start, waypoints..., goal
    geo = local2geodetic(points, scenario.origin)
    home = Home(lat=deg_to_e7(geo[0, 0]) / 1e7, lon=deg_to_e7(geo[0, 1]) / 1e7,
                alt=round(float(geo[0, 2]), 2))
    yaw = math.nan if settings.firmware == "px4" else 0.0  # PX4: NaN keeps its yaw mode
    relative = [(g[0], g[1], _unambiguous(round(float(g[2]) - home.alt, 2))) for g in geo[1:]]

    takeoff_lat, takeoff_lon, takeoff_alt = relative[0]
    commands = [_nav(MAV_CMD_NAV_TAKEOFF, takeoff_lat, takeoff_lon, takeoff_alt, param4=yaw)]
    if settings.speed is not None:
        commands.append(_do(MAV_CMD_DO_CHANGE_SPEED, _SPEED_TYPE_GROUND, settings.speed,
                            _THROTTLE_UNCHANGED))
    frame, heights = _waypoint_heights(geo[1:], home.alt, scenario, settings.altitude_frame)
    commands += [
        _nav(MAV_CMD_NAV_WAYPOINT, lat, lon, alt, param2=settings.acceptance_radius, param4=yaw,
             frame=frame)
        for (lat, lon, _), alt in zip(relative[1:], heights[1:], strict=True)
    ]
    goal_lat, goal_lon, goal_alt = relative[-1]
    if settings.end == "rtl":
        commands.append(_do(MAV_CMD_NAV_RETURN_TO_LAUNCH))
    elif settings.end == "land":
        commands.append(_nav(MAV_CMD_NAV_LAND, goal_lat, goal_lon, 0.0, param4=yaw))
    elif settings.end == "loiter":
        commands.append(_nav(MAV_CMD_NAV_LOITER_UNLIM, goal_lat, goal_lon, goal_alt, param4=yaw))

    if len(commands) > settings.max_items:
        raise InputError(
            f"the mission needs {len(commands)} items at --tolerance {settings.tolerance:g} m,"
            f" more than --max-items {settings.max_items}; raise --tolerance or --max-items"
        )
    items = [
        MissionItem(seq=seq, current=int(seq == 0), **fields)
        for seq, fields in enumerate(commands)
    ]
    hover = settings.speed if settings.speed is not None else Mission.hover_speed
    return Mission(items=items, home=home, firmware=settings.firmware, hover_speed=hover)


def _unambiguous(alt: float) -> float:
    """``alt`` (m in the item's frame, whole cm), 0.00 lifted to 0.01: to ArduPilot a
    waypoint at altitude 0 means "keep the current altitude" (``ModeAuto::loc_from_cmd``,
    in any frame: above home, AMSL or above terrain)."""
    return 0.01 if alt == 0.0 else alt


def _nav(command: int, lat: float, lon: float, alt: float,
         frame: int = MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, **params: float) -> dict:
    """Fields of a positional item (default ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``)."""
    return dict(frame=frame, command=command, x=deg_to_e7(lat), y=deg_to_e7(lon), z=alt,
                **params)


def _waypoint_heights(geo: np.ndarray, home_alt: float, scenario: Scenario, frame: str):
    """The waypoints' frame and altitudes (m, to 1 cm): above home, AMSL, or above the DEM
    ground right under each (bilinear, the ground the vehicle's terrain data gives)."""
    if frame == "amsl":
        return MAV_FRAME_GLOBAL_INT, [_unambiguous(round(float(h), 2)) for h in geo[:, 2]]
    if frame == "terrain":
        model = scenario.terrain.model
        lat = np.array([deg_to_e7(v) / 1e7 for v in geo[:, 0]])
        lon = np.array([deg_to_e7(v) / 1e7 for v in geo[:, 1]])
        ground = model.ground_at(lat, lon)
        return MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, [_unambiguous(round(float(h), 2))
                                                  for h in geo[:, 2] - ground]
    return MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, [_unambiguous(round(float(h) - home_alt, 2))
                                               for h in geo[:, 2]]


def _check_frame(settings: ExportSettings, scenario: Scenario) -> None:
    if settings.altitude_frame not in ALTITUDE_FRAMES:
        raise InputError(f"unknown altitude frame {settings.altitude_frame!r} (choose"
                         f" {', '.join(ALTITUDE_FRAMES)})")
    if settings.altitude_frame != "terrain":
        return
    if settings.firmware == "px4":
        raise InputError("--altitude-frame terrain: PX4 does not fly missions in"
                         " MAV_FRAME_GLOBAL_TERRAIN_ALT; use relative or amsl")
    if scenario.terrain is None:
        raise InputError("--altitude-frame terrain needs terrain: a \"terrain\" section in"
                         " the scenario")


def _do(command: int, param1: float = 0.0, param2: float = 0.0, param3: float = 0.0) -> dict:
    """Fields of an item without a position (``MAV_FRAME_MISSION``)."""
    return dict(frame=MAV_FRAME_MISSION, command=command,
                param1=param1, param2=param2, param3=param3)


def _check_settings(settings: ExportSettings) -> None:
    if settings.end not in END_ACTIONS:
        raise InputError(f"unknown end action {settings.end!r} (choose {', '.join(END_ACTIONS)})")
    if settings.firmware not in FIRMWARES:
        raise InputError(f"unknown firmware {settings.firmware!r} (choose {', '.join(FIRMWARES)})")
    if not settings.tolerance > 0:
        raise InputError(f"--tolerance must be > 0 m (got {settings.tolerance:g})")
    if not settings.acceptance_radius > 0:
        raise InputError(
            f"--acceptance-radius must be > 0 m (got {settings.acceptance_radius:g})"
        )
    if settings.speed is not None and not settings.speed > 0:
        raise InputError(f"--speed must be > 0 m/s (got {settings.speed:g})")
    if settings.max_items < 2:
        raise InputError(f"--max-items must be >= 2 (got {settings.max_items})")
