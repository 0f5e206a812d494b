"""NFZ spheres as autopilot exclusion fences.

A fence circle is 2D: the autopilot forbids the whole infinite vertical cylinder
of the circle. Exported with the sphere's radius, that cylinder contains the
sphere, so it is conservative horizontally, but it also forbids flying over or
under the zone, which a 3D plan may legitimately do. A zone is therefore
exported only when no flown leg (climb and descent included) enters its
cylinder; the others are returned so the caller can say which were left out.
"""

from __future__ import annotations

import numpy as np

from ..cost import segment_squared_distances
from ..geodesy import local2geodetic
from ..scenario import Scenario
from .item import (
    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    MAV_FRAME_GLOBAL,
    MAV_MISSION_TYPE_FENCE,
    MissionItem,
    deg_to_e7,
)
from .safety import FlownRoute


def cylinder_entered(route: FlownRoute, scenario: Scenario) -> np.ndarray:
    """(n,) bool: whether any leg of ``route`` passes over, under or through zone i."""
    if scenario.nfz_count == 0 or len(route.points) < 2:
        return np.zeros(scenario.nfz_count, dtype=bool)
    flat = route.points * [1.0, 1.0, 0.0]
    centers = scenario.nfz_centers * [1.0, 1.0, 0.0]
    horizontal = np.sqrt(segment_squared_distances(flat[:-1], flat[1:], centers))
    return np.any(horizontal < scenario.nfz_radii, axis=0)


def exclusion_fence(route: FlownRoute, scenario: Scenario) -> tuple[list[MissionItem], list[int]]:
    """Fence items for the zones ``route`` stays out of, and the indices of the others.

    Items are ``MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION`` (param1 = radius, m) in
    ``MAV_FRAME_GLOBAL`` as QGroundControl and MAVSDK send them, seq from 0.
    """
    entered = cylinder_entered(route, scenario)
    exported = np.nonzero(~entered)[0]
    geo = local2geodetic(scenario.nfz_centers[exported], scenario.origin)
    items = [
        MissionItem(
            seq=seq, frame=MAV_FRAME_GLOBAL, command=MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
            current=int(seq == 0), autocontinue=0, param1=float(scenario.nfz_radii[zone]),
            x=deg_to_e7(lat), y=deg_to_e7(lon), mission_type=MAV_MISSION_TYPE_FENCE,
        )
        for seq, (zone, (lat, lon, _)) in enumerate(zip(exported, geo, strict=True))
    ]
    return items, [int(i) for i in np.nonzero(entered)[0]]
