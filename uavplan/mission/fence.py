"""NFZ as autopilot exclusion fences: circles for spheres and cylinders, polygons for prisms.

A fence circle or polygon is 2D: the autopilot forbids the whole infinite vertical
column over its footprint. Exported with a sphere's radius, a cylinder's circle or a
prism's polygon, that column contains the zone, so it is conservative horizontally,
but it also forbids flying over or under the zone, which a 3D plan may legitimately
do. A zone is therefore exported only when no flown leg (climb and descent included)
enters its footprint, nor comes within the lean of the geodetic vertical from local z
(:func:`column_lean`); the others are returned so the caller can say which were left
out. Items are ordered as a ``.plan`` file and MAVSDK's importer give them back:
polygon vertices first (``MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION``, param1 = the
polygon's vertex count), then circles (``MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION``,
param1 = radius, m).
"""

from __future__ import annotations

import numpy as np

from ..world.geodesy import geodetic2local, local2geodetic
from ..world.scenario import Scenario
from .item import (
    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MAV_FRAME_GLOBAL,
    MAV_MISSION_TYPE_FENCE,
    MissionItem,
    deg_to_e7,
)
from .safety import FlownRoute


def cylinder_entered(route: FlownRoute, scenario: Scenario) -> np.ndarray:
    """(n,) bool: whether any leg of ``route`` passes over, under or through zone i's
    footprint (its fence column), or comes within :func:`column_lean` of it."""
    if scenario.nfz_count == 0 or len(route.points) < 2:
        return np.zeros(scenario.nfz_count, dtype=bool)
    gap = scenario.zones.footprint_gap(route.points[:-1], route.points[1:])
    return np.any(gap < column_lean(route.points, scenario), axis=0)


def column_lean(points: np.ndarray, scenario: Scenario) -> float:
    """How far (m, plan view) the fence column over a footprint can be from the local
    vertical at the heights of ``points`` (n, 3, local ENU): the autopilot's column is
    the geodetic vertical over the footprint's latitudes and longitudes, which leans
    from local z by about the distance from the origin over the Earth's radius (6 mrad
    at 40 km: 0.5 m at 80 m up). The largest shift at the points, 10 % + 1 cm more for
    what a leg between them may add (the shift is smooth, about z x offset / R)."""
    up = local2geodetic(points, scenario.origin)
    up[:, 2] -= points[:, 2]  # down the geodetic vertical to about local z = 0
    ground = geodetic2local(up, scenario.origin)
    shift = np.linalg.norm(ground[:, :2] - points[:, :2], axis=1)
    return float(shift.max()) * 1.1 + 0.01


def exclusion_fence(route: FlownRoute, scenario: Scenario) -> tuple[list[MissionItem], list[int]]:
    """Fence items for the zones ``route`` stays out of, and the indices of the others.

    Items are in ``MAV_FRAME_GLOBAL`` as QGroundControl and MAVSDK send them, seq from 0.
    """
    entered = cylinder_entered(route, scenario)
    zones = scenario.zones
    fields: list[dict] = []
    prisms = zones.prisms
    for k in np.flatnonzero(~entered[prisms.index]):
        vertices = prisms.vertices[k, : prisms.counts[k]]
        flat = np.column_stack([vertices, np.zeros(len(vertices))])
        for lat, lon, _ in local2geodetic(flat, scenario.origin):
            fields.append(dict(command=MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                               param1=float(len(vertices)), lat=lat, lon=lon))
    for shape in (zones.spheres, zones.cylinders):
        keep = np.flatnonzero(~entered[shape.index])
        if not len(keep):
            continue
        centers = shape.centers[keep]  # a sphere's centre, a cylinder's at the ground
        if centers.shape[1] == 2:
            centers = np.column_stack([centers, np.zeros(len(keep))])
        for k, (lat, lon, _) in zip(keep, local2geodetic(centers, scenario.origin),
                                    strict=True):
            fields.append(dict(command=MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
                               param1=float(shape.radii[k]), lat=lat, lon=lon,
                               zone=int(shape.index[k])))
    fields = fields[:len(fields) - _circle_count(fields)] + sorted(
        fields[len(fields) - _circle_count(fields):], key=lambda f: f["zone"])
    items = [
        MissionItem(
            seq=seq, frame=MAV_FRAME_GLOBAL, command=f["command"], current=int(seq == 0),
            autocontinue=0, param1=f["param1"], x=deg_to_e7(f["lat"]), y=deg_to_e7(f["lon"]),
            mission_type=MAV_MISSION_TYPE_FENCE,
        )
        for seq, f in enumerate(fields)
    ]
    return items, [int(i) for i in np.nonzero(entered)[0]]


def _circle_count(fields: list[dict]) -> int:
    return sum(f["command"] == MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION for f in fields)
