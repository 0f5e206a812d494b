"""``uavplan plan``: scenario in, path or mission file out."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import InputError, NoFeasiblePathError
from ..fileio import write_atomic
from ..planner import PlanResult, plan
from ..scenario import ALGORITHMS, load_scenario
from .common import progress_bar, report_errors

OUTPUT_SUFFIXES = (".json",)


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
    help="Write the result; the format follows the extension (.json).",
)
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no summary.")
@report_errors
def plan_command(scenario, algorithm, particles, iterations, seed, handles, samples, output, quiet):
    """Plan an obstacle-free path through SCENARIO (a JSON scenario file).

    Exits 0 with a feasible path, 2 on bad input, 3 when no feasible path was
    found (no file is written then).

    \b
    Examples:
      uavplan plan missions/irchel-park.json
      uavplan plan missions/irchel-park.json -a npso --seed 1 -o path.json
      uavplan plan scene.json -a wpso --particles 200 --iterations 150 -q -o out.json
    """
    if output is not None and output.suffix.lower() not in OUTPUT_SUFFIXES:
        raise InputError(
            f"{output}: unknown output format {output.suffix or '(none)'!r}"
            f" (use {', '.join(OUTPUT_SUFFIXES)})"
        )
    loaded = load_scenario(scenario)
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
    if output is not None:
        write_atomic(output, json.dumps(result.to_dict(), indent=1) + "\n")
        if not quiet:
            click.echo(f"wrote {output}", err=True)


def summary(result: PlanResult) -> str:
    """One-paragraph human summary of a plan, metres and seconds."""
    return (
        f"{result.algorithm}: cost {result.cost:.2f}  length {result.length:.2f} m"
        f"  min clearance {result.min_clearance:.2f} m"
        f" (required {result.scenario.clearance:g} m)"
        f"  {'feasible' if result.feasible else 'INFEASIBLE'}  {result.wall_time:.2f} s"
    )
