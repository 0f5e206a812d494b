"""NFZ as autopilot exclusion fences: circles for spheres and cylinders, polygons for prisms.

A fence circle or polygon is 2D: the autopilot forbids the whole infinite vertical
column over its footprint. Exported with a sphere's radius, a cylinder's circle or a
prism's polygon, that column contains the zone, so it is conservative horizontally,
but it also forbids flying over or under the zone, which a 3D plan may legitimately
do, and the flown track strays from the legs by up to the track margin
(:mod:`uavplan.world.track_margin`). The column is the geodetic vertical over the
footprint, which is the local vertical (:mod:`uavplan.world.geodesy`) at any distance
from the origin. A zone is therefore fenced only when every flown leg (climb and
descent included) keeps the track margin plus :data:`FENCE_ROUNDING` from its footprint
in plan view; an ordinary flight then never touches the fence. Of those, the zones
nearest the path are fenced first while the autopilot's fence store holds them
(:class:`FenceCapacity`, measured in :mod:`uavplan.link.storage`); a zone that does not
fit is passed over for the next. The zones left out are returned so
the caller can name them. Items are ordered as a ``.plan`` file and MAVSDK's importer
give them back: polygon vertices first (``MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION``,
param1 = the polygon's vertex count), then circles (``MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION``,
param1 = radius, m), each in zone order.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..world.geodesy import geodetic2local, local2geodetic
from ..world.scenario import Scenario
from ..world.solids import Cylinders, Prisms
from ..world.spheres import Spheres
from ..world.zones import Zones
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


def footprint_gaps(route: FlownRoute, scenario: Scenario) -> np.ndarray:
    """(n,) least plan-view distance (m) of any leg of ``route`` from zone i's footprint
    (its fence column near local z), negative where a leg passes over, under or through it."""
    if scenario.nfz_count == 0 or len(route.points) < 2:
        return np.full(scenario.nfz_count, np.inf)
    return scenario.zones.footprint_gap(route.points[:-1], route.points[1:]).min(axis=0)


def cylinder_entered(route: FlownRoute, scenario: Scenario, margin: float = 0.0) -> np.ndarray:
    """(n,) bool: whether any leg of ``route`` passes over, under or through zone i's
    footprint (its fence column), or comes within ``margin`` (m, plan view) plus
    :data:`FENCE_ROUNDING` of it."""
    if scenario.nfz_count == 0 or len(route.points) < 2:
        return np.zeros(scenario.nfz_count, dtype=bool)
    return footprint_gaps(route, scenario) < margin + FENCE_ROUNDING


class FenceCapacity(Protocol):
    """How much fence an autopilot holds (:class:`uavplan.link.storage.FenceStore`)."""

    name: str

    def holds(self, polygons: Sequence[int], circles: int) -> bool:
        """Whether polygons of these vertex counts and ``circles`` circles fit."""
        ...

    def limit(self) -> str:
        """What it holds, e.g. "at most 70 fence items in 560 bytes"."""
        ...

    def usage(self, fence: Sequence[MissionItem]) -> str:
        """What ``fence`` takes, e.g. "54 items, 556 bytes"."""
        ...


@dataclass
class ExclusionFence:
    """Fence items and the zones left out of them (indices into the scenario's zones)."""

    items: list[MissionItem]
    beside: list[int] = field(default_factory=list)  # a leg is within the margin in plan view
    unheld: list[int] = field(default_factory=list)  # the autopilot's fence store is full


def exclusion_fence(route: FlownRoute, scenario: Scenario, margin: float,
                    store: FenceCapacity | None = None) -> ExclusionFence:
    """Fence items for the zones every leg of ``route`` keeps ``margin`` (m, plan view)
    from, nearest the path first while ``store`` (None: no limit) holds them.

    Items are in ``MAV_FRAME_GLOBAL`` as QGroundControl and MAVSDK send them, seq from 0.
    """
    gaps = footprint_gaps(route, scenario)
    beside = cylinder_entered(route, scenario, margin)
    shapes = _zone_fences(scenario)
    polygons: list[int] = []
    circles = 0
    fenced: list[int] = []
    unheld: list[int] = []
    for zone in sorted(np.flatnonzero(~beside), key=lambda i: (gaps[i], i)):
        vertices = [f for f in shapes[zone] if f["command"] == _VERTEX]
        more = [len(vertices)] if vertices else []
        if store is None or store.holds(polygons + more, circles + (not vertices)):
            polygons += more
            circles += not vertices
            fenced.append(int(zone))
        else:
            unheld.append(int(zone))
    kept = sorted(fenced)
    fields = [f for zone in kept for f in shapes[zone] if f["command"] == _VERTEX]
    fields += [f for zone in kept for f in shapes[zone] if f["command"] != _VERTEX]
    items = [
        MissionItem(
            seq=seq, frame=MAV_FRAME_GLOBAL, command=f["command"], current=int(seq == 0),
            autocontinue=0, param1=f["param1"], x=deg_to_e7(f["lat"]), y=deg_to_e7(f["lon"]),
            mission_type=MAV_MISSION_TYPE_FENCE,
        )
        for seq, f in enumerate(fields)
    ]
    return ExclusionFence(items, [int(i) for i in np.flatnonzero(beside)], sorted(unheld))


_VERTEX = MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION


def _zone_fences(scenario: Scenario) -> dict[int, list[dict]]:
    """Each zone's fence fields (command, param1, lat, lon): a prism's polygon vertices,
    a sphere's circle about its centre, a cylinder's about its centre at the ground."""
    zones = scenario.zones
    out: dict[int, list[dict]] = {}
    prisms = zones.prisms
    for k, zone in enumerate(prisms.index):
        vertices = prisms.vertices[k, : prisms.counts[k]]
        flat = np.column_stack([vertices, np.zeros(len(vertices))])
        out[int(zone)] = [dict(command=_VERTEX, param1=float(len(vertices)), lat=lat, lon=lon)
                          for lat, lon, _ in local2geodetic(flat, scenario.origin)]
    for shape in (zones.spheres, zones.cylinders):
        if not len(shape.index):
            continue
        centers = shape.centers  # a sphere's centre, a cylinder's at the ground
        if centers.shape[1] == 2:
            centers = np.column_stack([centers, np.zeros(len(centers))])
        for zone, radius, (lat, lon, _) in zip(shape.index, shape.radii,
                                               local2geodetic(centers, scenario.origin),
                                               strict=True):
            out[int(zone)] = [dict(command=MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
                                   param1=float(radius), lat=lat, lon=lon)]
    return out


def fence_clearances(fence: list[MissionItem], route: FlownRoute,
                     scenario: Scenario) -> list[tuple[str, float]]:
    """Each exclusion circle's and polygon's least plan-view distance (m) from the legs
    of ``route``, less :data:`FENCE_ROUNDING` (negative: a leg crosses its column), named
    by its first item: ``("circle at item 6", 0.29)``. Inclusion fences are left alone."""
    circles: list[tuple[int, MissionItem]] = []
    polygons: list[tuple[int, list[MissionItem]]] = []
    k = 0
    while k < len(fence):
        item = fence[k]
        if item.command == MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION:
            circles.append((k, item))
        elif item.command == _VERTEX:
            n = max(1, int(item.param1))
            polygons.append((k, fence[k:k + n]))
            k += n
            continue
        k += 1
    if len(route.points) < 2 or not (circles or polygons):
        return []

    def ground(items: list[MissionItem]) -> np.ndarray:
        where = np.array([[i.lat, i.lon, scenario.origin.alt] for i in items]).reshape(-1, 3)
        return geodetic2local(where, scenario.origin)[:, :2]

    rings = []
    for _, vertices in polygons:
        ring = ground(vertices)
        x, y = ring.T
        rings.append(ring if np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) >= 0
                     else ring[::-1])  # counter-clockwise, as Prisms hold them
    nc, npoly = len(circles), len(polygons)
    zones = Zones(
        Spheres.empty(),
        Cylinders(np.arange(nc), ground([c for _, c in circles]).reshape(-1, 2),
                  np.array([c.param1 for _, c in circles], float), np.zeros(nc),
                  np.full(nc, np.inf)),
        Prisms.from_polygons(np.arange(nc, nc + npoly), rings, np.zeros(npoly),
                             np.full(npoly, np.inf)))
    gaps = zones.footprint_gap(route.points[:-1], route.points[1:]).min(axis=0)
    gaps -= FENCE_ROUNDING
    names = [f"circle at item {k}" for k, _ in circles]
    names += [f"polygon at items {k}-{k + len(v) - 1}" for k, v in polygons]
    return list(zip(names, gaps.tolist(), strict=True))
