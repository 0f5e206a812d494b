"""GeoJSON (RFC 7946) for web maps: the flown route and the NFZ footprints.

A FeatureCollection of

* one ``LineString``: the legs as flown (home, climb, waypoints, ...), with the
  altitude of every vertex in metres above home in its properties;
* one ``Point`` per route vertex (label, altitude above home);
* one ``Polygon`` per NFZ: its true horizontal footprint — a sphere's widest
  section or a cylinder's circle (``CIRCLE_VERTICES`` vertices, counter-clockwise),
  a prism's polygon — with its ``shape``, bottom and top (a sphere's centre too) in
  metres above the scenario origin's height (``top`` null: no ceiling), and its
  ``name`` when the zone has one.

Positions are [longitude, latitude] in WGS84 degrees, rounded to 1e-7.
Export only: there is no reader.
"""

from __future__ import annotations

import json

import numpy as np

from ...world.geodesy import local2geodetic
from ...world.scenario import Scenario
from ..model import Mission
from ..safety import flown_route

CIRCLE_VERTICES = 72
_DIGITS = 7


def dumps(mission: Mission, scenario: Scenario) -> str:
    """GeoJSON text of ``mission``'s flown route and ``scenario``'s NFZ footprints."""
    route = flown_route(mission, scenario)
    geo = local2geodetic(route.points, scenario.origin)
    relative = np.round(geo[:, 2] - mission.home.alt, 3)
    positions = [_position(lat, lon) for lat, lon, _ in geo]
    features = [_feature(
        {"type": "LineString", "coordinates": positions},
        kind="route", name=scenario.name, length_m=round(route.length, 3),
        home_altitude_m_amsl=mission.home.alt, labels=route.labels,
        altitude_m_above_home=relative.tolist(),
    )]
    features += [
        _feature({"type": "Point", "coordinates": position}, kind="vertex", label=label,
                 altitude_m_above_home=float(alt))
        for position, label, alt in zip(positions, route.labels, relative, strict=True)
    ]
    zones = scenario.zones
    limits = zones.limits()
    radius = {int(i): float(r) for shape in (zones.spheres, zones.cylinders)
              for i, r in zip(shape.index, shape.radii, strict=True)}
    for i, outline in enumerate(zones.outlines()):
        flat = np.column_stack([outline, np.zeros(len(outline))])
        if zones.kind[i] == "sphere":  # as before: the section at the centre's height
            flat[:, 2] = 0.5 * (limits[i, 0] + limits[i, 1])
        geo_outline = local2geodetic(flat, scenario.origin)
        coordinates = [_position(lat, lon) for lat, lon, _ in geo_outline]
        extra: dict = {} if scenario.zone_names[i] is None else {"name": scenario.zone_names[i]}
        if i in radius:
            extra["radius_m"] = radius[i]
        if zones.kind[i] == "sphere":
            extra["center_m_above_origin"] = float(0.5 * (limits[i, 0] + limits[i, 1]))
        top = float(limits[i, 1])
        features.append(_feature(
            {"type": "Polygon", "coordinates": [coordinates + coordinates[:1]]},
            kind="nfz", nfz=i, shape=str(zones.kind[i]), **extra,
            clearance_m=scenario.clearance, bottom_m_above_origin=float(limits[i, 0]),
            top_m_above_origin=top if np.isfinite(top) else None,
        ))
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=1,
                      allow_nan=False) + "\n"


def _position(lat: float, lon: float) -> list[float]:
    return [round(float(lon), _DIGITS), round(float(lat), _DIGITS)]


def _feature(geometry: dict, **properties: object) -> dict:
    return {"type": "Feature", "geometry": geometry, "properties": properties}
