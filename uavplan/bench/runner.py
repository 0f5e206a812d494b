"""Run every (case, algorithm, seed) once, in parallel, each result cached as JSON.

A run's cache file is ``<cache>/<case>-<algorithm>-s<seed>.json``. It is reused
when its fingerprint (scenario file contents, swarm size, iterations, time
budget, :data:`~uavplan.bench.runs.BENCH_VERSION` and the source of the modules that shape a
result) matches the run asked for, so an interrupted benchmark resumes where it
stopped and a changed planner is re-run.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import re
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from ..core.fileio import write_atomic
from ..core.jsonfields import json_text
from ..planning.planner import plan
from ..world.scenario import Scenario, load_scenario
from .runs import Case, RunSpec, diversity_summary, thin_path

SWARMS = ("cpso", "wpso", "npso")
AUTO = "auto"  # the default pipeline (uavplan.planning.auto)
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

Progress = Callable[[int, int], None]


def find_cases(folder: Path, numbers: Iterable[int], dims: Iterable[str]) -> list[Case]:
    """The paper cases ``caseNN.json`` / ``caseNN-3d.json`` in ``folder`` that were asked for."""
    wanted_numbers, wanted_dims = set(numbers), set(dims)
    found = []
    for path in sorted(folder.glob("case*.json")):
        match = re.fullmatch(r"case(\d+)(-3d)?\.json", path.name)
        if match is None:
            continue
        case = Case(int(match[1]), "3d" if match[2] else "2d", path)
        if case.number in wanted_numbers and case.dims in wanted_dims:
            found.append(case)
    return found


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` in this process and return its JSON-ready record."""
    scenario = load_scenario(spec.case.path)
    if spec.algorithm in SWARMS:
        record = _swarm_record(scenario, spec)
    elif spec.algorithm == AUTO:
        record = _auto_record(scenario, spec)
    else:
        from . import peers  # optional dependencies, imported where they are used

        record = peers.run_peer(scenario, spec)
    straight = float(np.linalg.norm(scenario.goal - scenario.start))
    return {
        "key": spec.key,
        "fingerprint": spec.fingerprint(),
        "case": spec.case.name,
        "number": spec.case.number,
        "dims": spec.case.dims,
        "algorithm": spec.algorithm,
        "seed": spec.seed,
        "size": float(scenario.bounds_max[0] - scenario.bounds_min[0]),
        "nfz": scenario.nfz_count,
        "straight": straight,
        "optimum": planar_optimum_length(scenario),
        **record,
    }


def planar_optimum_length(scenario: Scenario) -> float:
    """Exact shortest feasible length (m) of a planar case: zones + clearance, no margin
    (:func:`uavplan.planning.exact.planar_optimum`); NaN for 3D or when no path exists."""
    if not scenario.planar:
        return float("nan")
    from ..planning.exact import planar_optimum

    route = planar_optimum(scenario)
    return float("nan") if route is None else route.length


def run_all(
    specs: list[RunSpec],
    jobs: int,
    cache: Path | None,
    progress: Progress,
    fresh: bool = False,
    scheduler: str | None = None,
) -> list[dict[str, Any]]:
    """Records of ``specs`` in order: from ``cache`` where valid, else run on ``jobs`` cores,
    or on the Dask distributed cluster at ``scheduler`` (its workers need uavplan and the
    scenario files at the same paths); the cache is written here either way."""
    records: dict[str, dict[str, Any]] = {}
    todo = []
    for spec in specs:
        cached = None if fresh or cache is None else _read_cached(cache, spec)
        if cached is None:
            todo.append(spec)
        else:
            records[spec.key] = cached
    done = len(records)
    progress(done, len(specs))
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)

    def keep(record: dict[str, Any]) -> None:
        nonlocal done
        records[record["key"]] = record
        if cache is not None:
            write_atomic(cache / f"{record['key']}.json", json_text(record))
        done += 1
        progress(done, len(specs))

    if scheduler is not None and todo:
        _run_on_cluster(todo, scheduler, keep)
    elif jobs <= 1 or len(todo) <= 1:
        for spec in todo:
            keep(run_one(spec))
    else:
        for name in BLAS_THREAD_VARIABLES:  # one BLAS thread per worker: no oversubscription
            os.environ.setdefault(name, "1")
        context = multiprocessing.get_context("spawn")  # fresh workers read those variables
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = [pool.submit(run_one, spec) for spec in todo]
            for future in as_completed(futures):
                keep(future.result())
    return [records[spec.key] for spec in specs]


def _run_on_cluster(todo: list[RunSpec], scheduler: str, keep) -> None:
    """Run ``todo`` on the Dask cluster at ``scheduler``, keeping records as they finish."""
    from distributed import Client  # the cluster extra
    from distributed import as_completed as finished

    with Client(scheduler, timeout=30) as client:
        futures = client.map(run_one, todo, pure=False)
        for future in finished(futures):
            keep(future.result())


def default_jobs() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _swarm_record(scenario: Scenario, spec: RunSpec) -> dict[str, Any]:
    result = plan(
        scenario, algorithm=spec.algorithm, particles=spec.particles,
        iterations=spec.iterations, seed=spec.seed,
    )
    return {
        "particles": result.particles,
        "iterations": result.iterations,
        "handles": result.handle_count,
        "samples": result.sample_count,
        "cost": result.cost,
        "length": result.length,
        "min_clearance": result.min_clearance,
        "feasible": result.feasible,
        "wall_time": result.wall_time,
        **diversity_summary(result.diversity_history),
        "best_cost_history": result.best_cost_history.tolist(),
        "diversity_history": result.diversity_history.tolist(),
        "path": thin_path(result.path),
    }


def _auto_record(scenario: Scenario, spec: RunSpec) -> dict[str, Any]:
    result = plan(scenario, algorithm=AUTO, seed=spec.seed)
    nan = float("nan")
    return {
        "particles": result.particles,
        "iterations": result.iterations,
        "handles": result.handle_count,
        "samples": result.sample_count,
        "cost": result.length,
        "length": result.length,
        "min_clearance": result.min_clearance,
        "feasible": result.feasible,
        "wall_time": result.wall_time,
        "curve": result.curve,
        "final_diversity": nan,
        "mean_diversity": nan,
        "best_cost_history": [],
        "diversity_history": [],
        "path": thin_path(result.path),
    }


def _read_cached(cache: Path, spec: RunSpec) -> dict[str, Any] | None:
    try:
        record = json.loads((cache / f"{spec.key}.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if record.get("fingerprint") == spec.fingerprint() else None
