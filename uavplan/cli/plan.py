"""``uavplan plan``: scenario in, path or mission file out."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click
from click.core import ParameterSource

from ..errors import InputError, NoFeasiblePathError
from ..fileio import write_atomic
from ..link.url import parse_url
from ..mission.build import END_ACTIONS, FIRMWARES, ExportSettings
from ..mission.export import export_mission
from ..mission.formats import WRITABLE_SUFFIXES, write_mission
from ..plot import pyplot, save_plan_figure
from ..scenario import ALGORITHMS, load_scenario
from .common import progress_bar, report_errors
from .upload import upload_and_report

OUTPUT_SUFFIXES = (".json", *WRITABLE_SUFFIXES)
_POSITIVE = click.FloatRange(min=0.0, min_open=True)
_MISSION_OPTIONS = ("end", "speed", "acceptance_radius", "tolerance", "max_items", "firmware")


@click.command("plan")
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-a", "--algorithm", type=click.Choice(ALGORITHMS), help="PSO variant [npso].")
@click.option("--particles", type=click.IntRange(min=1), help="Swarm size [scenario or 100].")
@click.option("--iterations", type=click.IntRange(min=1), help="Iterations [scenario or 100].")
@click.option("--seed", type=int, help="Random seed; the same seed gives the same path [1].")
@click.option("--handles", type=click.IntRange(min=1), help="Handle points K [3].")
@click.option("--samples", type=click.IntRange(min=8), help="Path samples M in the swarm [auto].")
@click.option(
    "-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
    help="Write the result; the format follows the extension: .json (path),"
    " .plan (QGroundControl), .waypoints (Mission Planner), .geojson (map).",
)
@click.option("--end", type=click.Choice(END_ACTIONS), default="land", show_default=True,
              help="Mission end action after the goal.")
@click.option("--speed", type=_POSITIVE, help="Ground speed m/s set after takeoff [vehicle's].")
@click.option("--acceptance-radius", type=_POSITIVE, default=1.0, show_default=True,
              help="Waypoint acceptance radius, m.")
@click.option("--tolerance", type=_POSITIVE, default=1.0, show_default=True,
              help="Largest distance, m, of a straight leg from the smoothed path.")
@click.option("--max-items", type=click.IntRange(min=2), default=700, show_default=True,
              help="Most mission items to write (16 KB ArduPilot boards hold ~724).")
@click.option("--geofence", is_flag=True,
              help="Add NFZs no leg flies over or under as exclusion circles (.plan only).")
@click.option("--firmware", type=click.Choice(FIRMWARES), default="ardupilot",
              show_default=True, help="Autopilot the mission is for.")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path),
              help="Also draw the plan (top view, altitude profile) to a PNG.")
@click.option("--upload", "upload_url", metavar="URL",
              help="Then upload the mission to a vehicle and verify it (see uavplan upload).")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no summary.")
@report_errors
def plan_command(scenario, algorithm, particles, iterations, seed, handles, samples, output,
                 end, speed, acceptance_radius, tolerance, max_items, geofence, firmware, plot,
                 quiet, upload_url):
    """Plan an obstacle-free path through SCENARIO (a JSON scenario file).

    A mission output (.plan, .waypoints, .geojson) holds takeoff, straight legs
    that stay within --tolerance of the path, and the --end action; every leg
    is checked against every NFZ and the bounds before anything is written.

    Exits 0 with a feasible path, 2 on bad input, 3 when no feasible path was
    found, 4 when a flown leg would be unsafe (no file is written then).

    \b
    Examples:
      uavplan plan missions/irchel-park.json
      uavplan plan missions/irchel-park.json -a npso --seed 1 -o path.json
      uavplan plan missions/paper/case10.json -a wpso --particles 200 -q -o out.json
      uavplan plan missions/irchel-park.json --firmware px4 --geofence -o irchel.plan
      uavplan plan missions/irchel-park.json --plot irchel.png
    """
    suffix = output.suffix.lower() if output is not None else None
    if output is not None and suffix not in OUTPUT_SUFFIXES:
        raise InputError(
            f"{output}: unknown output format {output.suffix or '(none)'!r}"
            f" (use {', '.join(OUTPUT_SUFFIXES)})"
        )
    vehicle_url = parse_url(upload_url) if upload_url else None
    if vehicle_url is not None and suffix in (None, ".json"):
        raise InputError("--upload needs a mission output: -o NAME.plan or -o NAME.waypoints")
    if suffix in (None, ".json"):
        _refuse_mission_options(click.get_current_context())
    if geofence and suffix != ".plan":
        raise InputError("--geofence needs a .plan output: only QGroundControl plans hold a fence")
    if plot is not None:
        pyplot()  # fail on a missing extra before spending time planning
    loaded = load_scenario(scenario)
    # The planner (scipy.interpolate, ~0.4 s) is imported here, not at start-up, and
    # before plan() starts its clock: the reported time is planning only.
    from ..planner import plan

    total = iterations or loaded.planner.iterations
    with progress_bar("planning", total, quiet) as progress:
        result = plan(
            loaded, algorithm=algorithm, particles=particles, iterations=iterations,
            seed=seed, handles=handles, samples=samples, progress=progress,
        )
    if not quiet:
        click.echo(summary(result))
    if not result.feasible:
        raise NoFeasiblePathError(
            f"{scenario}: no feasible path found by {result.algorithm} (seed {result.seed}):"
            f" best path comes within {result.min_clearance:.2f} m of an NFZ surface,"
            f" {result.scenario.clearance:g} m required; try more --particles/--iterations"
            " or another --seed"
        )
    if plot is not None:
        save_plan_figure(result, plot)
    if suffix == ".json":
        write_atomic(output, json.dumps(result.to_dict(), indent=1) + "\n")
        if not quiet:
            click.echo(f"wrote {output}", err=True)
    elif output is not None:
        settings = ExportSettings(end=end, speed=speed, acceptance_radius=acceptance_radius,
                                  tolerance=tolerance, max_items=max_items, firmware=firmware)
        exported = export_mission(result.path, result.scenario, settings, geofence)
        write_mission(output, exported.mission, result.scenario)
        if not quiet:
            for line in exported.warnings():
                click.echo(f"uavplan: warning: {line}", err=True)
            fence = f" and {len(exported.mission.fence)} fence items" if geofence else ""
            gap = exported.report.min_clearance
            clear = f", legs clear every NFZ by >= {gap:.2f} m" if math.isfinite(gap) else ""
            click.echo(
                f"wrote {output}: {len(exported.mission.items)} mission items{fence}{clear}",
                err=True,
            )
        if vehicle_url is not None:
            upload_and_report(exported.mission, vehicle_url, quiet=quiet)


def _refuse_mission_options(ctx: click.Context) -> None:
    """Mission options given for a path-only run would be silently ignored: say so."""
    for name in _MISSION_OPTIONS:
        if ctx.get_parameter_source(name) == ParameterSource.COMMANDLINE:
            flag = "--" + name.replace("_", "-")
            raise InputError(
                f"{flag} shapes a mission: use it with -o NAME.plan, .waypoints or .geojson"
            )


def summary(result) -> str:
    """One-paragraph human summary of a plan, metres and seconds."""
    return (
        f"{result.algorithm}: cost {result.cost:.2f}  length {result.length:.2f} m"
        f"  min clearance {result.min_clearance:.2f} m"
        f" (required {result.scenario.clearance:g} m)"
        f"  {'feasible' if result.feasible else 'INFEASIBLE'}  {result.wall_time:.2f} s"
    )
