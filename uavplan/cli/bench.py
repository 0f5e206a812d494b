"""``uavplan bench``: run the paper's comparison (and peers), write a Markdown report."""

from __future__ import annotations

import csv
import io
import platform
import time
from pathlib import Path

import click

from ..core.errors import InputError
from ..core.fileio import write_atomic
from ..world.scenario import PLANNER_LIMITS
from .common import progress_bar, report_errors

CSV_FIELDS = ("case", "dims", "algorithm", "seed", "particles", "iterations", "cost", "length",
              "straight", "optimum", "min_clearance", "feasible", "wall_time", "final_diversity",
              "mean_diversity", "budget")
SCHEDULER_TIMEOUT = 10.0  # s a --scheduler has to answer


@click.command("bench")
@click.option("--cases", default="1-10", show_default=True,
              help="Paper case numbers: a list and/or ranges, e.g. 1,2 or 1-4,9.")
@click.option("--dims", type=click.Choice(["2d", "3d", "both"]), default="both",
              show_default=True, help="Planar cases (the paper's), their 3D twins, or both.")
@click.option("--seeds", type=click.IntRange(1, 10_000), default=5, show_default=True,
              help="Seeds per case and algorithm (the paper used 5; 30 for statistics).")
@click.option("--peers", is_flag=True, help="Also run pyswarms and OMPL (the bench extra).")
@click.option("--auto", "with_auto", is_flag=True,
              help="Also run the default pipeline (auto) and report its optimality gap"
              " (with --peers: and BIT* at its wall time).")
@click.option("--particles", type=click.IntRange(2, PLANNER_LIMITS["particles"]),
              help="Override every case's swarm size.")
@click.option("--iterations", type=click.IntRange(1, PLANNER_LIMITS["iterations"]),
              help="Override every case's iterations.")
@click.option("--missions", type=click.Path(file_okay=False, path_type=Path),
              default=Path("missions/paper"), show_default=True, help="Folder of caseNN.json.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("bench-report"), show_default=True, help="Report folder.")
@click.option("--cache", type=click.Path(file_okay=False, path_type=Path),
              help="Per-run JSON cache [MISSIONS/.cache].")
@click.option("--fresh", is_flag=True, help="Ignore cached runs (they are still rewritten).")
@click.option("--jobs", type=click.IntRange(1, 1024), help="Parallel processes [all cores].")
@click.option("--scheduler", metavar="ADDRESS",
              help="Run on a Dask distributed cluster (e.g. tcp://host:8786) instead of"
              " local processes; cache and report stay here.")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar.")
@report_errors
def bench_command(cases, dims, seeds, peers, with_auto, particles, iterations, missions, out,
                  cache, fresh, jobs, scheduler, no_figures, quiet):
    """Benchmark c-PSO, w-PSO and n-PSO on the paper's ten cases; write OUT/report.md.

    Runs every case x algorithm x seed (seeds 1..N) in parallel, caching each run
    as JSON so an interrupted benchmark resumes. With --peers, pyswarms'
    GlobalBest/LocalBest PSO minimise the same cost and OMPL's RRT*/BIT* plan
    the same scenes with n-PSO's wall time. With --auto the default pipeline runs
    too, and the report gives its length over the exact planar optimum and, with
    --peers, over OMPL BIT* given the same wall time.

    \b
    Examples:
      uavplan bench --seeds 30 --peers --out docs/paper-report
      uavplan bench --seeds 10 --auto --peers --out docs/default-report
      uavplan bench --cases 1,2 --dims 2d --seeds 2 --iterations 20 --out /tmp/b
    """
    from ..bench.runner import AUTO, SWARMS, RunSpec, default_jobs, find_cases, run_all  # scipy

    numbers = _parse_numbers(cases)
    wanted = ("2d", "3d") if dims == "both" else (dims,)
    found = find_cases(missions, numbers, wanted)
    if not found:
        raise InputError(f"{missions}: no paper cases {cases} ({dims}) found (caseNN.json)")
    cache = cache if cache is not None else missions / ".cache"
    if scheduler is not None:
        _check_scheduler(scheduler)
    jobs = jobs or default_jobs()
    began = time.perf_counter()
    missing: dict[str, str] = {}
    algorithms = list(SWARMS) + ([AUTO] if with_auto else [])
    if peers:
        from ..bench.peers import OMPL, PYSWARMS, missing_peers

        missing = missing_peers()
        for name, reason in missing.items():
            click.echo(f"uavplan: bench: {name} skipped: {reason}", err=True)
        algorithms += [a for a in PYSWARMS if a not in missing]
    specs = [RunSpec(case, a, seed, particles, iterations)
             for case in found for a in algorithms for seed in range(1, seeds + 1)]
    cached_before = _count_cached(specs, cache, fresh)
    with progress_bar("swarms", len(specs), quiet) as progress:
        records = run_all(specs, jobs, cache, progress, fresh, scheduler)
    if peers:
        budgets = {(r["case"], r["seed"]): r["wall_time"] for r in records
                   if r["algorithm"] == "npso"}
        planners = [RunSpec(case, a, seed, budget=round(budgets[case.name, seed], 3))
                    for case in found for a in OMPL if a not in missing
                    for seed in range(1, seeds + 1)]
        if with_auto and "ompl-bitstar" not in missing:  # BIT* with auto's wall time
            from ..bench.peers import BITSTAR_AT_AUTO

            auto_times = {(r["case"], r["seed"]): r["wall_time"] for r in records
                          if r["algorithm"] == AUTO}
            planners += [RunSpec(case, BITSTAR_AT_AUTO, seed,
                                 budget=max(round(auto_times[case.name, seed], 3), 0.001))
                         for case in found for seed in range(1, seeds + 1)]
        cached_before += _count_cached(planners, cache, fresh)
        with progress_bar("planners", len(planners), quiet) as progress:
            records += run_all(planners, jobs, cache, progress, fresh, scheduler)
    out.mkdir(parents=True, exist_ok=True)
    figures = [] if no_figures else _figures(records, out, found)
    meta = {
        "title": "c-PSO, w-PSO and n-PSO on the paper's test cases"
                 + (", with peers" if peers else ""),
        "command": _command(cases, dims, seeds, peers, particles, iterations, out, with_auto),
        "runs": len(records), "cached": cached_before, "seeds": f"1..{seeds}", "jobs": jobs,
        "elapsed": time.perf_counter() - began,
        "run_time": sum(r["wall_time"] for r in records),
        "machine": _machine(), "versions": _versions(), "missing": missing,
    }
    from ..bench.report import render

    write_atomic(out / "report.md", render(records, meta, figures))
    write_atomic(out / "runs.csv", _csv(records))
    click.echo(f"wrote {out / 'report.md'} ({len(records)} runs, {len(figures)} figures,"
               f" {meta['elapsed']:.1f} s)", err=True)


def _check_scheduler(address: str) -> None:
    """Exit 2 at once when the cluster extra is missing or the scheduler does not answer."""
    try:
        from distributed import Client
    except ImportError as err:
        raise InputError(f"--scheduler needs dask distributed ({err});"
                         " pip install '.[cluster]'") from None
    try:
        with Client(address, timeout=SCHEDULER_TIMEOUT):
            pass
    except (OSError, TimeoutError, ValueError) as err:
        raise InputError(f"--scheduler {address}: cannot reach the Dask scheduler"
                         f" ({type(err).__name__}: {err})") from None


def _parse_numbers(text: str) -> list[int]:
    numbers = []
    try:
        for part in text.split(","):
            low, _, high = part.strip().partition("-")
            numbers += range(int(low), int(high or low) + 1)
    except ValueError:
        raise InputError(f"--cases: expected numbers and ranges like 1,2 or 1-4, got {text!r}")\
            from None
    return numbers


def _count_cached(specs: list, cache: Path, fresh: bool) -> int:
    if fresh:
        return 0
    return sum((cache / f"{s.key}.json").exists() for s in specs)


def _figures(records, out: Path, found) -> list[str]:
    try:
        from ..bench.figures import write_all
    except ImportError as err:
        click.echo(f"uavplan: bench: no figures: {err}; pip install '.[plot]'", err=True)
        return []
    try:
        return write_all(records, out, {case.name: case.path for case in found})
    except ImportError as err:
        click.echo(f"uavplan: bench: no figures: {err}; pip install '.[plot]'", err=True)
        return []


def _command(cases, dims, seeds, peers, particles, iterations, out, with_auto=False) -> str:
    parts = ["uavplan bench", f"--cases {cases}", f"--dims {dims}", f"--seeds {seeds}"]
    parts += ["--peers"] if peers else []
    parts += ["--auto"] if with_auto else []
    parts += [f"--particles {particles}"] if particles else []
    parts += [f"--iterations {iterations}"] if iterations else []
    return " ".join([*parts, f"--out {out}"])


def _machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from ..bench.runner import default_jobs

    return f"{model}, {default_jobs()} cores usable, {platform.system()}"


def _versions() -> str:
    from importlib import metadata

    names = ("numpy", "scipy", "pyswarms", "ompl", "matplotlib")
    found = [f"Python {platform.python_version()}"]
    for name in names:
        try:
            found.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            found.append(f"{name} not installed")
    return ", ".join(found)


def _csv(records) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_FIELDS, extrasaction="ignore")
    writer.writeheader()
    for record in records:
        writer.writerow({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in record.items()})
    return buffer.getvalue()
