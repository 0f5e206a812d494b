"""``uavplan check``: judge any mission file's flown legs against a scenario."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import UnsafeMissionError
from ..mission.formats import read_mission
from ..mission.safety import SafetyReport, assess
from ..scenario import load_scenario
from .common import report_errors


@click.command("check")
@click.argument("mission", type=click.Path(path_type=Path))
@click.argument("scenario", type=click.Path(path_type=Path))
@report_errors
def check_command(mission, scenario):
    """Check the straight legs of MISSION (.plan or .waypoints) against SCENARIO.

    Every leg from home through the last item is judged with the exact
    segment-sphere distance to every NFZ and against the bounds. Prints item
    count, length and clearance; exits 0 when safe, 4 with the offending legs
    listed, 2 on a malformed file.

    \b
    Example:
      uavplan check irchel.plan missions/irchel-park.json
    """
    loaded = read_mission(mission)
    report = assess(loaded, load_scenario(scenario))
    click.echo(summary(mission, len(loaded.items), report))
    for note in report.notes:
        click.echo(f"note: {note}")
    problems = report.problems()
    for line in problems:
        click.echo(f"UNSAFE {line}")
    if problems:
        raise UnsafeMissionError(
            f"{mission}: {len(problems)} unsafe or unverifiable leg(s); first: {problems[0]}"
        )


def summary(path: Path, item_count: int, report: SafetyReport) -> str:
    """Item count, legs, length (m) and the smallest NFZ clearance (m) of a checked mission."""
    route = report.route
    nearest = ""
    if len(report.leg_clearance) and report.leg_nearest.max() >= 0:
        k = int(report.leg_clearance.argmin())
        nearest = f" (nfz[{report.leg_nearest[k]}], leg {route.leg_name(k)})"
    clearance = (f"min clearance {report.min_clearance:.3f} m{nearest},"
                 f" {report.required:g} m required" if nearest else "no NFZ")
    return (f"{path}: {item_count} items, {len(route.points) - 1} legs, {route.length:.2f} m;"
            f" {clearance}")
