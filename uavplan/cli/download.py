"""``uavplan download``: what a vehicle holds, saved as a mission file."""

from __future__ import annotations

from pathlib import Path

import click

from ..core.errors import InputError
from ..core.fileio import check_writable
from ..link.upload import download_mission
from ..link.url import parse_url
from ..mission.formats import READABLE_SUFFIXES, write_mission
from ..mission.model import Home, Mission
from .common import report_errors
from .upload import link_options, signing_key_from


@click.command("download")
@link_options
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Mission file to write: .plan (with fence and rally) or .waypoints.")
@report_errors
def download_command(connect, baud, via, timeout, signing_key, autopilot, quiet, output):
    """Download the vehicle's mission, fence and rally points into a file.

    On ArduPilot the home item (seq 0) becomes the file's home position.
    Exit codes as for ``uavplan upload``: 2, 5, 6.

    \b
    Examples:
      uavplan download --connect udpin:0.0.0.0:14550 -o onboard.plan
      uavplan download --connect tcp:127.0.0.1:5760 -o onboard.waypoints
    """
    if output.suffix.lower() not in READABLE_SUFFIXES:
        raise InputError(
            f"{output}: unknown output format {output.suffix or '(none)'!r}"
            f" (use {', '.join(READABLE_SUFFIXES)})"
        )
    check_writable(output)  # before a transfer that may take minutes
    url = parse_url(connect, baud)
    key = signing_key_from(signing_key)
    mission = download_mission(url, via=via, timeout=timeout, signing_key=key,
                               autopilot=autopilot)
    if mission.home is None and mission.items:
        mission.home = stand_in_home(mission)
        if not quiet:
            click.echo("uavplan: warning: the vehicle keeps no home in its mission; the file's"
                       " home is the first item's position at 0 m", err=True)
    write_mission(output, mission)
    if not quiet:
        click.echo(
            f"wrote {output}: {len(mission.items)} mission, {len(mission.fence)} fence,"
            f" {len(mission.rally)} rally items from a {mission.firmware} vehicle", err=True,
        )


def stand_in_home(mission: Mission) -> Home:
    """A home for files that need one: the first item with a position, altitude 0 m AMSL."""
    placed = next((item for item in mission.items if item.x or item.y), mission.items[0])
    return Home(lat=placed.lat, lon=placed.lon, alt=0.0)
