"""Mission files, chosen by extension: ``.plan`` (QGroundControl), ``.waypoints``
(Mission Planner), ``.geojson`` (web maps, export only). Every write is atomic."""

from __future__ import annotations

from pathlib import Path

from ...core.fileio import read_input, write_atomic
from ...world.scenario import Scenario
from ..model import Mission
from . import qgc_plan, wpl
from .common import MissionFileError, mission_fault

READABLE_SUFFIXES = (".plan", ".waypoints")
WRITABLE_SUFFIXES = (".plan", ".waypoints", ".geojson")
_READERS = {".plan": qgc_plan.loads, ".waypoints": wpl.loads}

__all__ = [
    "READABLE_SUFFIXES", "WRITABLE_SUFFIXES", "MissionFileError", "dumps", "read_mission",
    "write_mission",
]


def dumps(mission: Mission, suffix: str, scenario: Scenario | None = None) -> str:
    """The text of ``mission`` in the format of ``suffix`` (GeoJSON also draws ``scenario``)."""
    suffix = suffix.lower()
    if suffix == ".plan":
        return qgc_plan.dumps(mission)
    if suffix == ".waypoints":
        return wpl.dumps(mission)
    if suffix == ".geojson":
        from . import geojson  # the flown-route check and pymap3d: not for upload/download

        if scenario is None:
            raise MissionFileError(".geojson draws the scenario's NFZ: it needs a scenario")
        return geojson.dumps(mission, scenario)
    raise MissionFileError(_unknown(suffix, WRITABLE_SUFFIXES))


def write_mission(path: str | Path, mission: Mission, scenario: Scenario | None = None) -> None:
    """Write ``mission`` to ``path`` atomically, in the format its extension names."""
    path = Path(path)
    fault = mission_fault(mission)
    if fault:
        raise MissionFileError(f"{path}: not written: {fault}")
    try:
        text = dumps(mission, path.suffix, scenario)
    except MissionFileError as err:
        raise MissionFileError(f"{path}: {err}") from None
    write_atomic(path, text)


def read_mission(path: str | Path) -> Mission:
    """Read a ``.plan`` or ``.waypoints`` file into a :class:`Mission`."""
    path = Path(path)
    reader = _READERS.get(path.suffix.lower())
    if reader is None:
        raise MissionFileError(f"{path}: {_unknown(path.suffix, READABLE_SUFFIXES)}")
    text = read_input(path, "mission", MissionFileError)
    if not text.strip():
        raise MissionFileError(f"{path}: file is empty")
    return reader(text, str(path))


def _unknown(suffix: str, known: tuple[str, ...]) -> str:
    return f"unknown mission format {suffix or '(none)'!r} (use {', '.join(known)})"
