"""Scenario files: the airspace a plan is made in.

A scenario is JSON. Coordinates are metres in a local frame (x east, y north, z up
the height above ``origin.alt``; :mod:`uavplan.world.geodesy`) whose (0, 0, 0) is ``origin``
(WGS84 degrees, ``alt`` metres AMSL); the bounds reach at most :data:`MAX_RANGE` from
it::

    {
      "name": "demo",
      "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
      "bounds": {"min": [0, 0, 0], "max": [400, 400, 80]},
      "start": [20, 20, 10],
      "goal": [380, 370, 20],
      "nfz": [{"center": [150, 160, 20], "radius": 25},
              {"shape": "cylinder", "center": [250, 100], "radius": 20, "ceiling": 60},
              {"shape": "prism", "polygon": [[50, 300], [120, 300], [90, 360]],
               "floor": 0, "ceiling": 45}],
      "clearance": 2.0,
      "planner": {"algorithm": "npso", "particles": 100, "iterations": 100}
    }

``nfz`` are solids (:mod:`uavplan.world.zones`): spheres (``center`` [x, y, z], ``radius``;
``"shape": "sphere"`` optional), vertical cylinders (``"shape": "cylinder"``, ``center``
[x, y], ``radius``, ``floor`` default 0, ``ceiling`` default unlimited) and polygon prisms
(``"shape": "prism"``, ``polygon`` [[x, y], ...]: simple, >= 3 vertices, either
orientation, closed or not; ``floor``, ``ceiling`` as for cylinders).
Any zone may carry a ``name`` (a non-empty, printable string of at most
:data:`MAX_ZONE_NAME` characters); messages then show it after the zone's index,
``nfz[3] "CHE-IRC-002 (Crane)"`` (:func:`zone_label`). Zones read from zone files are
named by :mod:`uavplan.world.zonefiles`.
``clearance`` (m, default 0) is the 3D distance the path keeps from every solid.
``planner`` is optional; its keys are those of :class:`PlannerSettings`. When
``bounds.min[2] == bounds.max[2]`` the scenario is planar and planned in 2D at
that altitude. Every fault raises :class:`~uavplan.core.errors.ScenarioError` whose
message names the file, the field and the fault.

Every number is bounded to a physical range at load time, so nothing downstream
(numpy, pymap3d, the swarm's arrays) meets an overflow or a size it cannot
allocate: see :data:`LIMITS` and :data:`PLANNER_LIMITS`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ScenarioError
from ..core.fileio import read_input
from ..core.jsonfields import FieldReader, kind, shown
from .fields import MAX_COORDINATE, MAX_LENGTH, MAX_ZONE_NAME, polygon, vector
from .geodesy import Origin
from .spheres import Spheres
from .zones import Zones

PSO_ALGORITHMS = ("npso", "wpso", "cpso")  # the paper's variants
ALGORITHMS = ("auto", *PSO_ALGORITHMS)  # auto: the default pipeline (uavplan.planning.auto)

# m: how far (plan view) the bounds may reach from the origin. uavplan's straight legs are
# straight in its plan view (uavplan.world.geodesy), an autopilot's in its own horizontal
# frame about home; the two part by about L^2 d / 8R^2 for a leg of L m d m out (< 3 mm
# for 2 km legs at 200 km) and the plan view's scale drifts by d^2/2R^2 (5e-4 at 200 km).
MAX_RANGE = 200_000.0
ALTITUDE_RANGE = (-500.0, 10_000.0)  # m AMSL: origin.alt (Dead Sea shore to 10 km)
# Largest planner settings accepted. They bound memory (the swarm evaluates
# particles x samples path segments at once, ~1 KB each with the zone tests) and
# are far above any real use (the paper: 200 particles, 150 iterations).
PLANNER_LIMITS = {"particles": 10_000, "iterations": 100_000, "handles": 50, "samples": 5_000}
PLANNER_MINIMA = {"particles": 1, "iterations": 1, "handles": 1, "samples": 8}
MAX_SWARM_SEGMENTS = 4_000_000  # particles x samples (default samples count as 400)
DEFAULT_SAMPLES_BOUND = 400  # the largest M the planner chooses by itself
MAX_SEED = 2**64 - 1  # numpy's SeedSequence takes any non-negative integer; 64 bits suffice


@dataclass(frozen=True)
class PlannerSettings:
    """Optimiser settings; ``None`` means "choose from the scenario"."""

    algorithm: str = "auto"
    particles: int = 100
    iterations: int = 100
    seed: int = 1
    handles: int | None = None
    samples: int | None = None


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated airspace. Arrays are float64, metres, local ENU."""

    name: str
    origin: Origin
    bounds_min: np.ndarray  # (3,)
    bounds_max: np.ndarray  # (3,)
    start: np.ndarray  # (3,)
    goal: np.ndarray  # (3,)
    # Zone i's sphere, or for a cylinder or prism a sphere holding the part of it that is
    # nearest to the bounds' heights: conservative stand-ins for sphere-only code. The
    # exact solids are ``zones``.
    nfz_centers: np.ndarray  # (n, 3)
    nfz_radii: np.ndarray  # (n,)
    clearance: float = 0.0
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    source: str = "<scenario>"
    zones: Zones | None = None  # the exact solids (None: the spheres above)
    airspace_note: str = ""  # how many zones the zone files gave, and how many were kept
    # zone i's name (None: unnamed), in the order of ``zones``; () when none is named
    zone_names: tuple[str | None, ...] = ()
    # the ground and the band above it to keep (uavplan.world.terrain_scene.TerrainSetting);
    # None: flat ground at z = 0
    terrain: Any = None

    def __post_init__(self) -> None:
        if self.zones is None:
            object.__setattr__(self, "zones", Zones.from_spheres(self.nfz_centers,
                                                                 self.nfz_radii))
        names = tuple(self.zone_names)
        if not names:
            names = (None,) * self.nfz_count
        if len(names) != self.nfz_count:
            raise ValueError(f"{len(names)} zone names for {self.nfz_count} zones")
        object.__setattr__(self, "zone_names", names)

    @property
    def planar(self) -> bool:
        """True when the bounds have zero height: plan in 2D at that altitude."""
        return bool(self.bounds_min[2] == self.bounds_max[2])

    @property
    def nfz_count(self) -> int:
        return int(self.nfz_radii.shape[0])

    def zone_label(self, i: int) -> str:
        """``nfz[i]``, or ``nfz[i] "its name"`` for a named zone."""
        return zone_label(i, self.zone_names)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as the JSON-ready dict :func:`parse_scenario` accepts."""
        out = {
            "name": self.name,
            "origin": {"lat": self.origin.lat, "lon": self.origin.lon, "alt": self.origin.alt},
            "bounds": {"min": self.bounds_min.tolist(), "max": self.bounds_max.tolist()},
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "nfz": [entry if name is None else {**entry, "name": name}
                    for entry, name in zip(self.zones.to_dicts(), self.zone_names,
                                           strict=True)],
            "clearance": self.clearance,
            "planner": {
                f.name: getattr(self.planner, f.name)
                for f in fields(PlannerSettings)
                if getattr(self.planner, f.name) is not None
            },
        }
        if self.terrain is not None:  # start and goal z are heights above the ground again
            out["start"] = [*self.start[:2].tolist(), self.terrain.start_agl]
            out["goal"] = [*self.goal[:2].tolist(), self.terrain.goal_agl]
            out["terrain"] = self.terrain.to_dict()
        return out

    def with_planner(self, **changes: Any) -> Scenario:
        """A copy whose planner settings have ``changes`` (``None`` values ignored)."""
        kept = {k: v for k, v in changes.items() if v is not None}
        settings = replace(self.planner, **kept)
        _check_planner(settings, self.source)
        return replace(self, planner=settings)


_KEYS = {"name", "origin", "bounds", "start", "goal", "nfz", "clearance", "planner", "airspace",
         "terrain"}
_REQUIRED = ("origin", "bounds", "start", "goal")


def load_scenario(path: str | Path, airspace: tuple = (), at: Any = None,
                  ignore: tuple[str, ...] = (), margin: float = 0.0,
                  around: np.ndarray | None = None, terrain: tuple = ()) -> Scenario:
    """Read and validate a scenario JSON file.

    ``airspace`` adds zone files (ED-269, ED-318 or GeoJSON, :mod:`uavplan.world.zonefiles`) to
    those the scenario's ``airspace`` list names (relative to the scenario file); ``at``
    (an aware datetime) and ``ignore`` (restrictions) filter their zones. A file zone is
    kept when it can come within the clearance + ``margin`` (m: the track margin the
    judged legs must also keep) + 1 m of the bounds (down to the ground), or, given
    ``around`` ((n, 2) latitude, longitude degrees: a mission's or a track's positions,
    judged wherever they are), of the box holding the bounds and those positions, at
    any height. ``terrain`` adds elevation files to the ``terrain`` section's
    (:mod:`uavplan.world.terrain_scene`); with terrain, zones' AGL limits are lifted onto
    the DEM before that test.
    """
    path = Path(path)
    text = read_input(path, "scenario", ScenarioError)
    if not text.strip():
        raise ScenarioError(f"{path}: file is empty, expected a JSON scenario")
    return parse_scenario(_Validator(str(path)).decode(text), source=str(path),
                          airspace=airspace, at=at, ignore=ignore, margin=margin,
                          around=around, terrain=terrain)


def parse_scenario(data: Any, source: str = "<scenario>", airspace: tuple = (),
                   at: Any = None, ignore: tuple[str, ...] = (), margin: float = 0.0,
                   around: np.ndarray | None = None, terrain: tuple = ()) -> Scenario:
    """Validate a decoded scenario dict; see the module docstring for the format."""
    v = _Validator(source)
    if not isinstance(data, dict):
        v.fail("", f"expected a JSON object, got {kind(data)}")
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        v.fail(shown(unknown[0]), "unknown key")
    for key in _REQUIRED:
        if key not in data:
            v.fail(key, "missing required key")

    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        v.fail("name", f"expected a string, got {kind(name)}")

    origin = v.obj(data["origin"], "origin", required=("lat", "lon", "alt"), allowed=())
    lat = v.bounded(origin["lat"], "origin.lat", -90.0, 90.0, "latitude")
    lon = v.bounded(origin["lon"], "origin.lon", -180.0, 180.0, "longitude")
    alt = v.bounded(origin["alt"], "origin.alt", *ALTITUDE_RANGE, "altitude (m AMSL)")

    bounds = v.obj(data["bounds"], "bounds", required=("min", "max"), allowed=())
    bmin = v.vec3(bounds["min"], "bounds.min")
    bmax = v.vec3(bounds["max"], "bounds.max")
    for axis, (lo, hi) in enumerate(zip(bmin, bmax, strict=True)):
        if lo > hi:
            v.fail("bounds", f"min[{axis}] = {lo:g} is greater than max[{axis}] = {hi:g}")
        if axis < 2 and lo == hi:
            v.fail("bounds", f"min[{axis}] equals max[{axis}]: the box has no area")
    reach = float(np.hypot(*np.maximum(np.abs(bmin[:2]), np.abs(bmax[:2]))))  # farthest corner
    if reach > MAX_RANGE:
        v.fail("bounds", f"the box reaches {reach / 1000:,.1f} km from the origin, more than the"
               f" {MAX_RANGE / 1000:g} km uavplan plans within: put the origin near the scene")

    clearance = v.number(data.get("clearance", 0.0), "clearance")
    if clearance < 0:
        v.fail("clearance", f"must be >= 0 m (got {clearance:g})")
    v.bounded(clearance, "clearance", 0.0, MAX_LENGTH, "clearance (m)")

    nfz = data.get("nfz", [])
    if not isinstance(nfz, list):
        v.fail("nfz", f"expected a list, got {kind(nfz)}")
    files = data.get("airspace", [])
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        v.fail("airspace", "expected a list of zone file names")
    note = ""
    model = None
    if "terrain" in data:
        from .terrain_scene import read_model

        model = read_model(v, data["terrain"], source, Origin(lat, lon, alt), bmin, bmax,
                           tuple(terrain))
    elif terrain:
        v.fail("terrain", "--terrain needs a \"terrain\" section giving min_agl")
    points = {key: v.vec3(data[key], key) for key in ("start", "goal")}
    if files or airspace:
        base = Path(source).parent
        paths = [base / f for f in files] + [Path(f) for f in airspace]
        floor = min(float(bmin[2]), 0.0)  # the climb and landing columns: down to z = 0
        if model is not None:  # or to the DEM ground under the start and the goal
            ground = model.ground(np.array([points["start"][:2], points["goal"][:2]]))
            floor = min(floor, float(np.nanmin(ground, initial=np.inf)) - alt)
        nfz, note = _with_airspace(nfz, paths, Origin(lat, lon, alt), bmin, bmax,
                                   clearance + margin, at, tuple(ignore), around, model, floor)
    zones = parse_zones(v, nfz, "nfz")
    names = zone_names(v, nfz, "nfz")
    centers, radii = zones.bounding_spheres(float(bmin[2]), float(bmax[2]))

    ground = None
    if model is not None:
        from .terrain_scene import parse_terrain

        ground, points["start"], points["goal"] = parse_terrain(
            v, data["terrain"], model, bmin, bmax, points["start"], points["goal"])
    for key in ("start", "goal"):
        p = points[key]
        if np.any(p < bmin) or np.any(p > bmax):
            v.fail(key, f"{_fmt(p)} is outside the bounds {_fmt(bmin)}..{_fmt(bmax)}")
        if zones.count:
            gap = zones.clearance(p[None], p[None])[0] - clearance
            worst = int(np.argmin(gap))
            if gap[worst] < 0:
                v.fail(
                    key,
                    f"{_fmt(p)} is inside {zone_label(worst, names)}"
                    f" ({_describe(zones, worst)}"
                    f" + clearance {clearance:g} m)",
                )
        points[key] = p

    settings = PlannerSettings()
    if "planner" in data:
        known = tuple(f.name for f in fields(PlannerSettings))
        raw = v.obj(data["planner"], "planner", required=(), allowed=known)
        settings = PlannerSettings(**{**settings.__dict__, **raw})
    _check_planner(settings, source)

    return Scenario(
        name=name,
        origin=Origin(lat, lon, alt),
        bounds_min=bmin,
        bounds_max=bmax,
        start=points["start"],
        goal=points["goal"],
        nfz_centers=centers,
        nfz_radii=radii,
        clearance=clearance,
        planner=settings,
        source=source,
        zones=zones,
        airspace_note=note,
        zone_names=names,
        terrain=ground,
    )


def _with_airspace(nfz: list, paths: list[Path], origin: Origin, bmin, bmax, clearance,
                   at, ignore, around, model=None, floor: float = 0.0) -> tuple[list, str]:
    """``nfz`` plus the zone files' zones (with their names) that are active, not ignored
    and can come within ``clearance`` (m; with any track margin) + 1 m of the region
    (:func:`load_scenario`): the bounds, down to ``floor`` (local z, m: the bottom of the
    climb and landing columns); and the summary lines (with the files' warnings). With a
    ground ``model`` (terrain) AGL limits are lifted onto it first (a floor over unknown
    ground drops below ``floor``)."""
    from .zonefiles import Region, reaching, read_zone_file, select

    low, high = np.array(bmin, float), np.array(bmax, float)
    low[2] = min(low[2], floor)  # the climb and landing columns
    geo = np.empty((0, 2)) if around is None else np.asarray(around, float).reshape(-1, 2)
    geo = geo[np.all(np.isfinite(geo), axis=1) & (np.abs(geo[:, 0]) <= 90.0)
              & (np.abs(geo[:, 1]) <= 180.0)]
    if len(geo):
        from .geodesy import geodetic2local

        local = geodetic2local(np.column_stack([geo, np.full(len(geo), origin.alt)]), origin)
        low[:2] = np.minimum(low[:2], local[:, :2].min(axis=0))
        high[:2] = np.maximum(high[:2], local[:, :2].max(axis=0))
        low[2], high[2] = -np.inf, np.inf
        low[:2] = np.maximum(low[:2], -MAX_COORDINATE)
        high[:2] = np.minimum(high[:2], MAX_COORDINATE)
    reach = clearance + 1.0
    region = Region(low, high, reach)
    files = [read_zone_file(path, origin, region) for path in paths]
    read = [z for f in files for z in f.zones]
    active = select(read, at, ignore)
    if model is not None:
        from .terrain_zones import on_terrain

        for zone in active:
            zone.entry = on_terrain(zone.entry, zone.agl, model, min(float(bmin[2]), floor))
    entries = [z.entry if z.name is None else {**z.entry, "name": z.name} for z in active]
    near = reaching(entries, low, high, reach)
    kept = [e for e, ok in zip(entries, near, strict=True) if ok]
    skipped = sum(f.skipped for f in files)
    faulty = sum(f.skipped_faulty for f in files)
    outside = ""
    if skipped:
        outside = f" ({skipped:,} more outside the region skipped unread"
        outside += f", {faulty:,} of them with unreadable positions)" if faulty else ")"
    note = (f"airspace: {len(read)} zone(s) read from {len(paths)} file(s){outside},"
            f" {len(active)} active and not ignored, {len(kept)} kept (the others cannot"
            " reach the bounds)")
    lines = [note] + [f"warning: {w}" for f in files for w in f.warnings]
    return list(nfz) + kept, "\n".join(lines)


_SHAPE_KEYS = {
    "sphere": (("center", "radius"), ("shape", "name")),
    "cylinder": (("shape", "center", "radius"), ("floor", "ceiling", "name")),
    "prism": (("shape", "polygon"), ("floor", "ceiling", "name")),
}


def zone_label(i: int, names: Sequence[str | None] = ()) -> str:
    """How messages name zone ``i``: ``nfz[i]``, or ``nfz[i] "name"`` when ``names``
    (one entry per zone, None: unnamed) gives it one."""
    i = int(i)
    name = names[i] if 0 <= i < len(names) else None
    return f"nfz[{i}]" if name is None else f'nfz[{i}] "{name}"'


def zone_names(v: FieldReader, entries: list, where: str) -> tuple[str | None, ...]:
    """Each zone dict's optional ``name``, None where it has none: a non-empty printable
    string of at most :data:`MAX_ZONE_NAME` characters, else a fault naming the field."""
    names: list[str | None] = []
    for i, zone in enumerate(entries):
        name = zone.get("name") if isinstance(zone, dict) else None
        if isinstance(zone, dict) and "name" in zone:
            at = f"{where}[{i}].name"
            if not isinstance(name, str):
                v.fail(at, f"expected a string, got {kind(name)}")
            if not name.strip():
                v.fail(at, "must not be empty")
            if len(name) > MAX_ZONE_NAME:
                v.fail(at, f"{len(name):,} characters, more than the largest accepted,"
                       f" {MAX_ZONE_NAME}")
            if not name.isprintable():
                v.fail(at, "holds a line break or another unprintable character")
        names.append(name)
    return tuple(names)


def parse_zones(v: FieldReader, entries: list, where: str) -> Zones:
    """Validate zone dicts (the ``nfz`` list) into :class:`~uavplan.world.zones.Zones`."""
    spheres: tuple[list, list, list] = ([], [], [])
    cylinders: tuple[list, list, list, list, list] = ([], [], [], [], [])
    prisms: tuple[list, list, list, list] = ([], [], [], [])
    for i, zone in enumerate(entries):
        at = f"{where}[{i}]"
        shape = zone.get("shape", "sphere") if isinstance(zone, dict) else "sphere"
        if shape not in _SHAPE_KEYS:
            v.fail(f"{at}.shape", f"unknown shape {shown(str(shape))!r} (choose sphere,"
                   " cylinder, prism)" if isinstance(shape, str) else
                   f"expected a string, got {kind(shape)}")
        required, optional = _SHAPE_KEYS[shape]
        zone = v.obj(zone, at, required=required, allowed=optional)
        if shape == "sphere":
            spheres[0].append(i)
            spheres[1].append(vector(v, zone["center"], f"{at}.center", 3))
            spheres[2].append(_radius(v, zone["radius"], f"{at}.radius"))
            continue
        floor = _height(v, zone.get("floor", 0.0), f"{at}.floor")
        ceiling = (float("inf") if "ceiling" not in zone
                   else _height(v, zone["ceiling"], f"{at}.ceiling"))
        if not floor < ceiling:
            v.fail(f"{at}.ceiling", f"must be above the floor ({ceiling:g} m <= {floor:g} m)")
        if shape == "cylinder":
            for column, value in zip(cylinders, (i, vector(v, zone["center"], f"{at}.center", 2),
                                                 _radius(v, zone["radius"], f"{at}.radius"),
                                                 floor, ceiling), strict=True):
                column.append(value)
        else:
            for column, value in zip(prisms, (i, polygon(v, zone["polygon"], f"{at}.polygon"),
                                              floor, ceiling), strict=True):
                column.append(value)
    shapes = [Spheres(np.array(spheres[0], np.intp), np.array(spheres[1], float).reshape(-1, 3),
                      np.array(spheres[2], float))]
    if cylinders[0] or prisms[0]:  # vertical solids: their module only when a scene has them
        from .solids import Cylinders, Prisms

        shapes += [Cylinders(np.array(cylinders[0], np.intp),
                             np.array(cylinders[1], float).reshape(-1, 2),
                             *(np.array(c, float) for c in cylinders[2:])),
                   Prisms.from_polygons(prisms[0], prisms[1], prisms[2], prisms[3])]
    return Zones(*shapes)


def _radius(v: FieldReader, value: Any, where: str) -> float:
    r = v.number(value, where, finite=True)
    if r <= 0:
        v.fail(where, f"must be > 0 m (got {r:g})")
    v.bounded(r, where, 0.0, MAX_LENGTH, "radius (m)")
    return r


def _height(v: FieldReader, value: Any, where: str) -> float:
    z = v.number(value, where, finite=True)
    v.bounded(z, where, -MAX_COORDINATE, MAX_COORDINATE, "height (m)")
    return z


def _describe(zones: Zones, i: int) -> str:
    """``radius 25 m`` for a sphere or cylinder, ``prism`` for a prism."""
    kind_i = zones.kind[i]
    if kind_i == "sphere":
        return f"radius {zones.spheres.radii[zones.spheres.index == i][0]:g} m"
    if kind_i == "cylinder":
        return f"cylinder, radius {zones.cylinders.radii[zones.cylinders.index == i][0]:g} m"
    return "prism"


def _check_planner(settings: PlannerSettings, source: str) -> None:
    v = _Validator(source)
    if not isinstance(settings.algorithm, str) or settings.algorithm not in ALGORITHMS:
        shown_name = (repr(shown(settings.algorithm)) if isinstance(settings.algorithm, str)
                      else kind(settings.algorithm))
        v.fail("planner.algorithm",
               f"unknown algorithm {shown_name} (choose {', '.join(ALGORITHMS)})")
    for key, low in PLANNER_MINIMA.items():
        value = getattr(settings, key)
        if value is None and key in ("handles", "samples"):
            continue
        v.integer(value, f"planner.{key}")
        if value < low:
            v.fail(f"planner.{key}", f"must be >= {low} (got {value})")
        if value > PLANNER_LIMITS[key]:
            v.fail(f"planner.{key}", f"{value} is more than the largest accepted,"
                   f" {PLANNER_LIMITS[key]}")
    segments = settings.particles * (settings.samples or DEFAULT_SAMPLES_BOUND)
    if segments > MAX_SWARM_SEGMENTS:
        v.fail("planner", f"particles x samples = {settings.particles} x"
               f" {settings.samples or DEFAULT_SAMPLES_BOUND} is more than the largest"
               f" accepted, {MAX_SWARM_SEGMENTS:,} (the swarm's arrays would not fit in memory)")
    v.integer(settings.seed, "planner.seed")
    if not 0 <= settings.seed <= MAX_SEED:
        v.fail("planner.seed", f"{settings.seed} is outside 0..2**64-1")


class _Validator(FieldReader):
    """The scenario schema on top of :class:`FieldReader`: finite numbers, 3-vectors."""

    def __init__(self, source: str):
        super().__init__(source, ScenarioError)

    def number(self, value: Any, where: str, nullable: bool = False,
               finite: bool = True) -> float:
        """A finite number: scenarios hold no NaN or infinity."""
        return super().number(value, where, nullable, finite)

    def vec3(self, value: Any, where: str) -> np.ndarray:
        """[x, y, z] in metres, each within +-MAX_COORDINATE."""
        xyz = np.array(self.numbers(value, where, 3, finite=True))
        for axis, x in enumerate(xyz):
            if abs(x) > MAX_COORDINATE:
                self.fail(f"{where}[{axis}]", f"{x:g} m is outside [-{MAX_COORDINATE:g},"
                          f" {MAX_COORDINATE:g}] m")
        return xyz


def _fmt(p: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in p) + "]"
