"""NFZ as autopilot exclusion fences: circles for spheres and cylinders, polygons for prisms.

A fence circle or polygon is 2D: the autopilot forbids the whole infinite vertical
column over its footprint. Exported with a sphere's radius, a cylinder's circle or a
prism's polygon, that column contains the zone, so it is conservative horizontally,
but it also forbids flying over or under the zone, which a 3D plan may legitimately
do. The column is the geodetic vertical over the footprint, which is the local
vertical (:mod:`uavplan.world.geodesy`) at any distance from the origin. A zone is
therefore exported only when no flown leg (climb and descent included) comes within
:data:`FENCE_ROUNDING` of its footprint; the others are returned so the caller can say
which were left out. Items are ordered as a ``.plan`` file and MAVSDK's importer give them back:
polygon vertices first (``MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION``, param1 = the
polygon's vertex count), then circles (``MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION``,
param1 = radius, m).
"""

from __future__ import annotations

import numpy as np

from ..world.geodesy import local2geodetic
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

FENCE_ROUNDING = 0.01  # m: fence positions are rounded to 1e-7 degree (<= 1.1 cm)


def cylinder_entered(route: FlownRoute, scenario: Scenario) -> np.ndarray:
    """(n,) bool: whether any leg of ``route`` passes over, under or through zone i's
    footprint (its fence column), or comes within :data:`FENCE_ROUNDING` of it."""
    if scenario.nfz_count == 0 or len(route.points) < 2:
        return np.zeros(scenario.nfz_count, dtype=bool)
    gap = scenario.zones.footprint_gap(route.points[:-1], route.points[1:])
    return np.any(gap < FENCE_ROUNDING, axis=0)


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
