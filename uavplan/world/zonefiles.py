"""Zone files: EUROCAE ED-269 JSON and GeoJSON (RFC 7946) airspace -> scenario zones.

Both formats are told apart by content, not by name: a GeoJSON ``FeatureCollection``
(``"type": "FeatureCollection"``), or ED-269 — a ``features`` list of zones whose
``geometry`` is a *list* of volumes.

* **ED-269.** Each zone has ``identifier``, ``name``, ``restriction``,
  ``applicability`` and ``geometry``: volumes ``{uomDimensions: "M"|"FT", lowerLimit,
  lowerVerticalReference: "AGL"|"AMSL", upperLimit, upperVerticalReference,
  horizontalProjection}`` with the projection ``{"type": "Polygon", "coordinates":
  [[[lon, lat], ...]]}`` or ``{"type": "Circle", "center": [lon, lat], "radius": r}``
  (r in the volume's unit). Each volume becomes one zone.
* **GeoJSON.** ``Polygon`` and ``MultiPolygon`` features (a prism per polygon) and
  ``Point`` features with a ``radius`` property (m; a cylinder). The limits are the
  same properties as ED-269's (``lowerLimit``, ``upperLimit``, their references,
  ``uomDimensions``); without them a zone reaches from the ground to unlimited height.
  ``identifier``, ``name``, ``restriction`` and ``applicability`` properties are read
  as in ED-269 when present.

Positions: [lon, lat] (WGS84 degrees) -> local ENU metres about the scenario origin,
by pymap3d at the origin's height. Heights: ``AMSL`` -> z = altitude - origin.alt;
``AGL`` -> z = height above the scenario's flat ground, z = 0 (without terrain; with it,
:func:`uavplan.world.terrain_zones.on_terrain` lifts AGL limits onto the DEM, and each
zone remembers which of its limits were AGL in ``agl``); ``FT`` -> x 0.3048 m. A
missing lower limit is the ground (z = 0), a missing upper limit unlimited. Polygon
holes are not cut out (the zone is the outer ring: conservative). A unit or reference
we do not support (e.g. ``WGS84`` ellipsoid heights) or any malformed zone is
:class:`~uavplan.core.errors.ScenarioError` (exit 2) naming the file, the zone's
identifier and the field.

Names: each zone is named for messages (:func:`uavplan.world.scenario.zone_label`): an ED-269
zone by its ``identifier`` and ``name``, ``CHE-IRC-002 (Crane)``; a GeoJSON feature by
its ``id`` (else its ``identifier`` property) and its ``name`` property; either alone
when only one is given, and no name without both. A zone of several volumes (polygons of
a ``MultiPolygon``) names each, ``CHE-IRC-002 (Crane) volume 2 of 3``. Whitespace runs
become one space and a name is cut to :data:`~uavplan.world.fields.MAX_ZONE_NAME` characters.

Filters: ``at`` (an aware :class:`datetime.datetime`) keeps only zones whose
``applicability`` covers it — its dates (``permanent: "YES"``, or
``startDateTime``..``endDateTime``) and its daily ``schedule``, as
:mod:`uavplan.world.schedule` reads them — and zones without ``applicability`` are always
active. ``ignore`` leaves out zones by ``restriction`` (e.g. ``REQ_AUTHORISATION``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScenarioError
from ..core.fileio import read_input
from ..core.jsonfields import FieldReader, kind, shown
from .fields import MAX_COORDINATE, MAX_LENGTH, MAX_ZONE_NAME, polygon
from .geodesy import Origin
from .schedule import Period, read_applicability
from .schedule import parse_time as parse_time  # re-exported: the CLI's --at

FOOT = 0.3048  # m
UNITS = {"M": 1.0, "FT": FOOT}
REFERENCES = ("AGL", "AMSL")
MAX_ZONES = 100_000  # per file


@dataclass
class AirspaceZone:
    """One zone read from a file, in local ENU metres, as a scenario ``nfz`` entry."""

    entry: dict  # {"shape": "prism"|"cylinder", ...}
    identifier: str
    restriction: str | None
    windows: list[Period] | None  # None: always active
    source: str = field(default="")
    name: str | None = None  # for messages: "CHE-IRC-002 (Crane)"; None: unnamed
    agl: tuple[bool, bool] = (False, False)  # floor, ceiling given above ground (AGL)

    def active(self, at: datetime | None) -> bool:
        """Whether the zone counts at ``at`` (aware; None: always)."""
        if at is None or self.windows is None:
            return True
        return any(period.covers(at) for period in self.windows)


def read_airspace(path: str | Path, origin: Origin) -> list[AirspaceZone]:
    """Every zone of an ED-269 or GeoJSON file, in the local frame of ``origin``."""
    path = Path(path)
    reader = _Reader(str(path), origin)
    text = read_input(path, "zone file", ScenarioError)
    if not text.strip():
        raise ScenarioError(f"{path}: file is empty, expected ED-269 or GeoJSON zones")
    data = reader.decode(text)
    if not isinstance(data, dict):
        reader.fail("", f"expected a JSON object, got {kind(data)}")
    features = data.get("features")
    if not isinstance(features, list):
        reader.fail("features", "expected a list of zones (ED-269) or features (GeoJSON)")
    if len(features) > MAX_ZONES:
        reader.fail("features", f"{len(features):,} zones, more than the largest accepted,"
                    f" {MAX_ZONES:,}")
    if data.get("type") == "FeatureCollection":
        zones = [z for i, f in enumerate(features) for z in reader.geojson(f, i)]
    elif all(isinstance(f, dict) and isinstance(f.get("geometry"), list) for f in features):
        zones = [z for i, f in enumerate(features) for z in reader.ed269(f, i)]
    else:
        reader.fail("", "neither a GeoJSON FeatureCollection nor ED-269 zones (a features list"
                    " whose geometry is a list of volumes)")
    for zone in zones:
        zone.source = str(path)
    return zones


class _Reader(FieldReader):
    def __init__(self, source: str, origin: Origin):
        super().__init__(source, ScenarioError)
        self.origin = origin

    # --- formats ----------------------------------------------------------------------

    def ed269(self, feature: dict, i: int) -> list[AirspaceZone]:
        ident = self._identifier(feature, i)
        where = f"zone {ident}"
        restriction = self._restriction(feature, where)
        windows = read_applicability(self, feature.get("applicability"), where)
        zones = []
        for j, volume in enumerate(feature["geometry"]):
            at = f"{where}: geometry[{j}]"
            volume = self.obj(volume, at)
            unit = self._unit(volume.get("uomDimensions"), f"{at}.uomDimensions")
            floor, ceiling = self._limits(volume, at, unit)
            self._agl = self._last_agl
            projection = self.obj(self.key(volume, "horizontalProjection", at),
                                  f"{at}.horizontalProjection")
            kind_ = projection.get("type")
            pat = f"{at}.horizontalProjection"
            if kind_ == "Polygon":
                rings = self.key(projection, "coordinates", pat)
                entry = self._prism(rings, f"{pat}.coordinates", floor, ceiling)
            elif kind_ == "Circle":
                center = self.key(projection, "center", pat)
                radius = self.number(self.key(projection, "radius", pat), f"{pat}.radius")
                entry = self._cylinder(center, radius * unit, f"{pat}", floor, ceiling)
            else:
                self.fail(f"{pat}.type", f"unsupported projection {shown(str(kind_))!r}"
                          " (Polygon or Circle)")
            zones.append(AirspaceZone(entry, ident, restriction, windows, agl=self._agl))
        for j, zone in enumerate(zones):
            zone.name = zone_name(feature.get("identifier"), feature.get("name"), j,
                                  len(zones), "volume")
        return zones

    def geojson(self, feature: Any, i: int) -> list[AirspaceZone]:
        feature = self.obj(feature, f"features[{i}]")
        props = feature.get("properties") or {}
        if not isinstance(props, dict):
            self.fail(f"features[{i}].properties", f"expected an object, got {kind(props)}")
        ident = self._identifier(props, i)
        where = f"zone {ident}"
        restriction = self._restriction(props, where)
        windows = read_applicability(self, props.get("applicability"), where)
        unit = self._unit(props.get("uomDimensions"), f"{where}: uomDimensions")
        floor, ceiling = self._limits(props, where, unit)
        self._agl = self._last_agl
        geometry = self.obj(self.key(feature, "geometry", where), f"{where}: geometry")
        kind_ = geometry.get("type")
        at = f"{where}: geometry"
        if kind_ == "Polygon":
            entries = [self._prism(self.key(geometry, "coordinates", at), f"{at}.coordinates",
                                   floor, ceiling)]
        elif kind_ == "MultiPolygon":
            polygons = self.key(geometry, "coordinates", at)
            if not isinstance(polygons, list) or not polygons:
                self.fail(f"{at}.coordinates", "expected a list of polygons")
            entries = [self._prism(p, f"{at}.coordinates[{k}]", floor, ceiling)
                       for k, p in enumerate(polygons)]
        elif kind_ == "Point":
            if "radius" not in props:
                self.fail(f"{where}: radius", "a Point zone needs a radius property (m)")
            radius = self.number(props["radius"], f"{where}: radius")
            entries = [self._cylinder(self.key(geometry, "coordinates", at), radius,
                                      at, floor, ceiling, center_key="coordinates")]
        else:
            self.fail(f"{at}.type", f"unsupported geometry {shown(str(kind_))!r}"
                      " (Polygon, MultiPolygon, or Point with a radius)")
        primary = feature.get("id")
        if not _nameable(primary):
            primary = props.get("identifier")
        noun = "polygon" if kind_ == "MultiPolygon" else "volume"
        agl = self._agl
        return [AirspaceZone(e, ident, restriction, windows,
                             name=zone_name(primary, props.get("name"), k, len(entries), noun),
                             agl=agl)
                for k, e in enumerate(entries)]

    # --- fields -----------------------------------------------------------------------

    def _identifier(self, record: dict, i: int) -> str:
        ident = record.get("identifier", record.get("name", f"#{i}"))
        return shown(str(ident))

    def _restriction(self, record: dict, where: str) -> str | None:
        value = record.get("restriction")
        if value is not None and not isinstance(value, str):
            self.fail(f"{where}: restriction", f"expected a string, got {kind(value)}")
        return value

    def _unit(self, value: Any, where: str) -> float:
        if value is None:
            return 1.0
        if not isinstance(value, str) or value.upper() not in UNITS:
            self.fail(where, f"unsupported unit {shown(str(value))!r} (M or FT)")
        return UNITS[value.upper()]

    def _limits(self, record: dict, where: str, unit: float) -> tuple[float, float]:
        """Floor and ceiling (m, local z on flat ground); which were AGL in ``_last_agl``
        (a missing lower limit is the ground: AGL)."""
        out, agl = [], []
        for key, default in (("lower", 0.0), ("upper", math.inf)):
            value = record.get(f"{key}Limit")
            if value is None:
                out.append(default)
                agl.append(key == "lower")
                continue
            height = self.number(value, f"{where}: {key}Limit") * unit
            ref = record.get(f"{key}VerticalReference")
            if ref is None:
                self.fail(f"{where}: {key}VerticalReference", "missing (AGL or AMSL)")
            if ref not in REFERENCES:
                self.fail(f"{where}: {key}VerticalReference", f"unsupported reference"
                          f" {shown(str(ref))!r} (AGL or AMSL; ellipsoid heights are not"
                          " supported)")
            z = height - self.origin.alt if ref == "AMSL" else height
            agl.append(ref == "AGL")
            if abs(z) > MAX_COORDINATE:
                self.fail(f"{where}: {key}Limit", f"{z:g} m is outside"
                          f" [-{MAX_COORDINATE:g}, {MAX_COORDINATE:g}] m")
            out.append(z)
        if not out[0] < out[1]:
            self.fail(f"{where}: upperLimit", f"must be above the lower limit ({out[1]:g} m"
                      f" <= {out[0]:g} m above the origin's ground)")
        self._last_agl = (agl[0], agl[1])
        return out[0], out[1]

    def _lon_lat(self, value: Any, where: str) -> tuple[float, float]:
        pair = self.numbers(value[:2] if isinstance(value, list) else value, where, 2,
                            finite=True)
        lon, lat = pair
        if not (-180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0):
            self.fail(where, f"[{lon:g}, {lat:g}] is not a [longitude, latitude] in degrees")
        return lon, lat

    def _local(self, lon_lat: list[tuple[float, float]], where: str) -> np.ndarray:
        from .geodesy import geodetic2local

        coords = np.array([[lat, lon, self.origin.alt] for lon, lat in lon_lat])
        xy = geodetic2local(coords, self.origin)[:, :2]
        far = np.flatnonzero(np.abs(xy).max(axis=1) > MAX_COORDINATE)
        if len(far):
            self.fail(where, f"a position is more than {MAX_COORDINATE:g} m from the origin")
        return xy

    def _prism(self, rings: Any, where: str, floor: float, ceiling: float) -> dict:
        if not isinstance(rings, list) or not rings or not isinstance(rings[0], list):
            self.fail(where, "expected [[[lon, lat], ...]] (an outer ring first)")
        ring = rings[0]
        lon_lat = [self._lon_lat(p, f"{where}[0][{k}]") for k, p in enumerate(ring)]
        if len(lon_lat) < 3:
            self.fail(f"{where}[0]", f"a polygon needs at least 3 vertices (got {len(lon_lat)})")
        xy = polygon(self, self._local(lon_lat, where).tolist(), f"{where}[0]")
        entry: dict = {"shape": "prism", "polygon": xy.tolist(), "floor": floor}
        if math.isfinite(ceiling):
            entry["ceiling"] = ceiling
        return entry

    def _cylinder(self, center: Any, radius: float, where: str, floor: float, ceiling: float,
                  center_key: str = "center") -> dict:
        lon, lat = self._lon_lat(center, f"{where}.{center_key}")
        if not 0.0 < radius <= MAX_LENGTH:
            self.fail(f"{where}.radius", f"must be > 0 and <= {MAX_LENGTH:g} m (got {radius:g} m)")
        xy = self._local([(lon, lat)], where)[0]
        entry: dict = {"shape": "cylinder", "center": xy.tolist(), "radius": radius,
                       "floor": floor}
        if math.isfinite(ceiling):
            entry["ceiling"] = ceiling
        return entry


def zone_name(identifier: Any, name: Any, part: int = 0, parts: int = 1,
              noun: str = "volume") -> str | None:
    """A file zone's name for messages: ``identifier (name)``, either alone, or None;
    ``... volume 2 of 3`` for ``part`` 1 of a zone of ``parts`` volumes. Strings (and a
    GeoJSON id's integers) count; whitespace runs become one space, unprintable
    characters are escaped and the result fits :data:`~uavplan.world.fields.MAX_ZONE_NAME`."""
    words = [_clean(x) for x in (identifier, name) if _nameable(x)]
    words = [w for w in words if w]
    if len(words) == 2 and words[0] == words[1]:
        words = words[:1]
    if not words:
        return None
    suffix = f" {noun} {part + 1} of {parts}" if parts > 1 else ""
    text = words[0] if len(words) == 1 else f"{words[0]} ({words[1]})"
    room = MAX_ZONE_NAME - len(suffix)
    if len(text) > room:
        text = text[:room - 3] + "..."
    return text + suffix


def _nameable(value: Any) -> bool:
    return isinstance(value, str) or (isinstance(value, int) and not isinstance(value, bool))


def _clean(value: Any) -> str:
    text = " ".join(str(value).split())
    return text if text.isprintable() else repr(text)[1:-1]


def select(zones: list[AirspaceZone], at: datetime | None = None,
           ignore: tuple[str, ...] = ()) -> list[AirspaceZone]:
    """The zones active ``at`` whose restriction is not in ``ignore``."""
    return [z for z in zones if z.active(at) and z.restriction not in set(ignore)]


def reaching(entries: list[dict], bounds_min: np.ndarray, bounds_max: np.ndarray,
             reach: float) -> list[bool]:
    """Whether each local zone entry's box comes within ``reach`` (m) of the bounds box,
    extended down to the ground (the climb and landing columns)."""
    low_b = np.array(bounds_min, float)
    low_b[2] = min(low_b[2], 0.0)
    high_b = np.asarray(bounds_max, float)
    out = []
    for e in entries:
        if e["shape"] == "cylinder":
            c, r = np.asarray(e["center"]), e["radius"]
            lo, hi = np.append(c - r, e["floor"]), np.append(c + r, e.get("ceiling", np.inf))
        else:
            p = np.asarray(e["polygon"])
            lo, hi = np.append(p.min(axis=0), e["floor"]), np.append(p.max(axis=0),
                                                                   e.get("ceiling", np.inf))
        gap = np.maximum(low_b - hi, 0.0) + np.maximum(lo - high_b, 0.0)
        out.append(bool(np.sqrt((gap * gap).sum()) <= reach))
    return out
