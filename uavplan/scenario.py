"""Scenario files: the airspace a plan is made in.

A scenario is JSON. Coordinates are metres in a local ENU frame (x east, y north,
z up) whose (0, 0, 0) is ``origin`` (WGS84 degrees, ``alt`` metres AMSL)::

    {
      "name": "demo",
      "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
      "bounds": {"min": [0, 0, 0], "max": [400, 400, 80]},
      "start": [20, 20, 10],
      "goal": [380, 370, 20],
      "nfz": [{"center": [150, 160, 20], "radius": 25}],
      "clearance": 2.0,
      "planner": {"algorithm": "npso", "particles": 100, "iterations": 100}
    }

``clearance`` (m, default 0) is the margin the path keeps from every NFZ surface.
``planner`` is optional; its keys are those of :class:`PlannerSettings`. When
``bounds.min[2] == bounds.max[2]`` the scenario is planar and planned in 2D at
that altitude. Every fault raises :class:`~uavplan.errors.ScenarioError` whose
message names the file, the field and the fault.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError
from .jsonfields import FieldReader, kind

ALGORITHMS = ("npso", "wpso", "cpso")


@dataclass(frozen=True)
class PlannerSettings:
    """Optimiser settings; ``None`` means "choose from the scenario"."""

    algorithm: str = "npso"
    particles: int = 100
    iterations: int = 100
    seed: int = 1
    handles: int | None = None
    samples: int | None = None


@dataclass(frozen=True)
class Origin:
    """Geodetic origin of the local frame: WGS84 degrees, altitude metres AMSL."""

    lat: float
    lon: float
    alt: float


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated airspace. Arrays are float64, metres, local ENU."""

    name: str
    origin: Origin
    bounds_min: np.ndarray  # (3,)
    bounds_max: np.ndarray  # (3,)
    start: np.ndarray  # (3,)
    goal: np.ndarray  # (3,)
    nfz_centers: np.ndarray  # (n, 3)
    nfz_radii: np.ndarray  # (n,)
    clearance: float = 0.0
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    source: str = "<scenario>"

    @property
    def planar(self) -> bool:
        """True when the bounds have zero height: plan in 2D at that altitude."""
        return bool(self.bounds_min[2] == self.bounds_max[2])

    @property
    def nfz_count(self) -> int:
        return int(self.nfz_radii.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """The scenario as the JSON-ready dict :func:`parse_scenario` accepts."""
        return {
            "name": self.name,
            "origin": {"lat": self.origin.lat, "lon": self.origin.lon, "alt": self.origin.alt},
            "bounds": {"min": self.bounds_min.tolist(), "max": self.bounds_max.tolist()},
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "nfz": [
                {"center": c.tolist(), "radius": float(r)}
                for c, r in zip(self.nfz_centers, self.nfz_radii, strict=True)
            ],
            "clearance": self.clearance,
            "planner": {
                f.name: getattr(self.planner, f.name)
                for f in fields(PlannerSettings)
                if getattr(self.planner, f.name) is not None
            },
        }

    def with_planner(self, **changes: Any) -> Scenario:
        """A copy whose planner settings have ``changes`` (``None`` values ignored)."""
        kept = {k: v for k, v in changes.items() if v is not None}
        settings = replace(self.planner, **kept)
        _check_planner(settings, self.source)
        return replace(self, planner=settings)


_KEYS = {"name", "origin", "bounds", "start", "goal", "nfz", "clearance", "planner"}
_REQUIRED = ("origin", "bounds", "start", "goal")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario JSON file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: cannot read scenario: {_reason(err)}") from None
    if not text.strip():
        raise ScenarioError(f"{path}: file is empty, expected a JSON scenario")
    return parse_scenario(_Validator(str(path)).decode(text), source=str(path))


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate a decoded scenario dict; see the module docstring for the format."""
    v = _Validator(source)
    if not isinstance(data, dict):
        v.fail("", f"expected a JSON object, got {kind(data)}")
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        v.fail(unknown[0], "unknown key")
    for key in _REQUIRED:
        if key not in data:
            v.fail(key, "missing required key")

    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        v.fail("name", f"expected a string, got {kind(name)}")

    origin = v.obj(data["origin"], "origin", required=("lat", "lon", "alt"))
    lat = v.number(origin["lat"], "origin.lat")
    lon = v.number(origin["lon"], "origin.lon")
    alt = v.number(origin["alt"], "origin.alt")
    if not -90.0 <= lat <= 90.0:
        v.fail("origin.lat", f"latitude {lat} is outside [-90, 90] degrees")
    if not -180.0 <= lon <= 180.0:
        v.fail("origin.lon", f"longitude {lon} is outside [-180, 180] degrees")

    bounds = v.obj(data["bounds"], "bounds", required=("min", "max"))
    bmin = v.vec3(bounds["min"], "bounds.min")
    bmax = v.vec3(bounds["max"], "bounds.max")
    for axis, (lo, hi) in enumerate(zip(bmin, bmax, strict=True)):
        if lo > hi:
            v.fail("bounds", f"min[{axis}] = {lo:g} is greater than max[{axis}] = {hi:g}")
        if axis < 2 and lo == hi:
            v.fail("bounds", f"min[{axis}] equals max[{axis}]: the box has no area")

    clearance = v.number(data.get("clearance", 0.0), "clearance")
    if clearance < 0:
        v.fail("clearance", f"must be >= 0 m (got {clearance:g})")

    nfz = data.get("nfz", [])
    if not isinstance(nfz, list):
        v.fail("nfz", f"expected a list, got {kind(nfz)}")
    centers = np.zeros((len(nfz), 3))
    radii = np.zeros(len(nfz))
    for i, zone in enumerate(nfz):
        where = f"nfz[{i}]"
        zone = v.obj(zone, where, required=("center", "radius"))
        centers[i] = v.vec3(zone["center"], f"{where}.center")
        radii[i] = v.number(zone["radius"], f"{where}.radius")
        if radii[i] <= 0:
            v.fail(f"{where}.radius", f"must be > 0 m (got {radii[i]:g})")

    points = {}
    for key in ("start", "goal"):
        p = v.vec3(data[key], key)
        if np.any(p < bmin) or np.any(p > bmax):
            v.fail(key, f"{_fmt(p)} is outside the bounds {_fmt(bmin)}..{_fmt(bmax)}")
        if len(radii):
            gap = np.linalg.norm(centers - p, axis=1) - radii - clearance
            worst = int(np.argmin(gap))
            if gap[worst] < 0:
                v.fail(
                    key,
                    f"{_fmt(p)} is inside nfz[{worst}] (radius {radii[worst]:g} m"
                    f" + clearance {clearance:g} m)",
                )
        points[key] = p

    settings = PlannerSettings()
    if "planner" in data:
        raw = v.obj(data["planner"], "planner", required=())
        known = {f.name for f in fields(PlannerSettings)}
        bad = sorted(set(raw) - known)
        if bad:
            v.fail(f"planner.{bad[0]}", "unknown key")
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
    )


def _check_planner(settings: PlannerSettings, source: str) -> None:
    v = _Validator(source)
    if settings.algorithm not in ALGORITHMS:
        v.fail(
            "planner.algorithm",
            f"unknown algorithm {settings.algorithm!r} (choose {', '.join(ALGORITHMS)})",
        )
    minimum = {"particles": 1, "iterations": 1, "handles": 1, "samples": 8}
    for key, low in minimum.items():
        value = getattr(settings, key)
        if value is None and key in ("handles", "samples"):
            continue
        if not isinstance(value, int) or isinstance(value, bool):
            v.fail(f"planner.{key}", f"expected an integer, got {kind(value)}")
        if value < low:
            v.fail(f"planner.{key}", f"must be >= {low} (got {value})")
    if not isinstance(settings.seed, int) or isinstance(settings.seed, bool):
        v.fail("planner.seed", f"expected an integer, got {kind(settings.seed)}")


class _Validator(FieldReader):
    """The scenario schema on top of :class:`FieldReader`: finite numbers, 3-vectors."""

    def __init__(self, source: str):
        super().__init__(source, ScenarioError)

    def number(self, value: Any, where: str, nullable: bool = False,
               finite: bool = True) -> float:
        """A finite number: scenarios hold no NaN or infinity."""
        return super().number(value, where, nullable, finite)

    def vec3(self, value: Any, where: str) -> np.ndarray:
        """[x, y, z] in metres."""
        return np.array(self.numbers(value, where, 3, finite=True))


def _fmt(p: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in p) + "]"


def _reason(err: Exception) -> str:
    return getattr(err, "strerror", None) or str(err)
