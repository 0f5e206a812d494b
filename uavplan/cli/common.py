"""Shared CLI plumbing: one-line errors with stable exit codes, progress on stderr."""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from ..core.errors import UavplanError


def report_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn :class:`UavplanError` into ``uavplan: error: ...`` on stderr and its exit code."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except UavplanError as err:
            click.echo(f"uavplan: error: {one_line(str(err))}", err=True)
            sys.exit(err.exit_code)
        except KeyboardInterrupt:
            click.echo("uavplan: interrupted", err=True)
            sys.exit(130)

    return wrapper


# what str.splitlines() splits on, and NUL: user text echoed in a message keeps it one line
_LINE_BREAKS = {ord(c): repr(c)[1:-1] for c in "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029\x00"}


def one_line(text: str) -> str:
    """``text`` with every line break escaped (a file's key or value may hold one)."""
    return text.translate(_LINE_BREAKS)


@contextmanager
def progress_bar(label: str, total: int, quiet: bool) -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback drawing a bar on stderr when it is a TTY."""
    if quiet or not sys.stderr.isatty():
        yield lambda done, total: None
        return
    with click.progressbar(length=total, label=label, file=sys.stderr, show_eta=True) as bar:
        shown = [0]

        def update(done: int, _total: int) -> None:
            bar.update(done - shown[0])
            shown[0] = done

        yield update


class FiniteRange(click.FloatRange):
    """``click.FloatRange`` that also refuses NaN (which passes every comparison) and
    infinity: an option such as ``--timeout nan`` is a usage error, not a silent no-op."""

    def convert(self, value: Any, param: click.Parameter | None,
                ctx: click.Context | None) -> float:
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return number


def airspace_options(command):
    """``--airspace FILE`` (repeatable), ``--at TIME`` and ``--ignore-restriction R``."""
    command = click.option(
        "--ignore-restriction", "ignore_restriction", multiple=True, metavar="RESTRICTION",
        help="Leave out zone-file zones with this restriction, e.g. REQ_AUTHORISATION"
        " (repeatable).")(command)
    command = click.option(
        "--at", "at_time", metavar="TIME",
        help="Keep only zone-file zones active at this ISO 8601 time, e.g. 2026-07-01T10:00Z"
        " [all zones].")(command)
    return click.option(
        "--airspace", multiple=True, type=click.Path(path_type=Path), metavar="FILE",
        help="ED-269 or GeoJSON zone file to add to the scenario's zones (repeatable).")(command)


def terrain_option(command):
    """``--terrain FILE`` (repeatable): elevation files added to the scenario's."""
    return click.option(
        "--terrain", "terrain", multiple=True, type=click.Path(path_type=Path), metavar="FILE",
        help="Elevation file (.hgt, .hgt.zip, GeoTIFF, ArduPilot .DAT) to add to the"
        " scenario's terrain files (repeatable; the scenario's terrain section gives"
        " min_agl).")(command)


def load_with_airspace(scenario: Path, airspace, at_time, ignore_restriction, quiet: bool,
                       loader: Callable[..., Any] | None = None, margin: float = 0.0,
                       around: Any = None, terrain=()):
    """The scenario with its and ``--airspace``'s zone files and ``--terrain``'s elevation
    files (read by ``loader``, default :func:`uavplan.world.scenario.load_scenario`);
    prints their summary. A file zone is kept when it can come within the clearance +
    ``margin`` (m, the track margin the judged legs keep) of the bounds or of ``around``
    ((n, 2) latitude, longitude degrees: the positions judged)."""
    if loader is None:
        from ..world.scenario import load_scenario as loader

    at = None
    if at_time is not None:
        from ..world.zonefiles import parse_time

        at = parse_time(at_time)
    loaded = loader(scenario, airspace=tuple(airspace), at=at, ignore=tuple(ignore_restriction),
                    margin=margin, around=around, terrain=tuple(terrain))
    if loaded.airspace_note and not quiet:
        click.echo(loaded.airspace_note, err=True)
    return loaded


def read_mission_with_home(path: Path):
    """The mission file at ``path``, refused (exit 2, naming the file) without a home:
    its relative altitudes would mean nothing."""
    from ..mission.formats import read_mission
    from ..mission.formats.common import MissionFileError

    mission = read_mission(path)
    if mission.home is None:
        raise MissionFileError(f"{path}: the mission has no home position (a .waypoints file"
                               " holds it in row 0): relative altitudes are undefined")
    return mission
