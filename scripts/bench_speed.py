"""Speed benchmark: our swarm kernel vs a per-particle loop vs pyswarms, the default
planner, and scaling in NFZ.

Prints, from one process (seed 1; the fast timings best of 3, the loop one run):

1. Case 10 of the paper (200 particles x 150 iterations, 40 NFZ, planar):
   * ``uavplan kernel``: a full n-PSO :func:`uavplan.planning.planner.plan` (whole swarm as arrays);
   * ``per-particle loop``: the same n-PSO loop, but each evaluation fits
     ``scipy.interpolate.splprep(s=0.2)`` through each particle's nodes, samples
     it and computes the same cost (length + depth penalty on exact segment
     distances) particle by particle, as a straightforward Python port of the
     paper would;
   * ``pyswarms``: GlobalBestPSO on our :class:`~uavplan.planning.swarm.PathProblem`;
   * c-PSO and w-PSO with our kernel, for n-PSO's time overhead on one core, and the
     default planner (``auto``);
   * as processes (issue 16): whole-process CPU of the default ``uavplan plan`` against
     ``-a npso`` at 200 x 150, and their ratio (goal <= 0.25), as this shell runs them and
     again with Python's bytecode cached (with ``PYTHONDONTWRITEBYTECODE`` set every process
     compiles every uavplan module it imports; ``pip install`` leaves them compiled).
2. A generated 5 km x 5 km x 150 m scene with 100, 300 and 1,000 spherical NFZ
   planned with the default settings (auto) and with n-PSO 100 x 100.
3. 10,000 spheres in a 400 m x 400 m x 80 m scene (radius 0.5-2 m, clearance 1 m),
   10,000 tiny ones (2-10 cm, clearance 0.5 m), and 10,000 tiny ones packed into a
   20 m cube on the straight line: default settings, goal <= 10 s on one core; the
   mission export (reduction and flown-leg check) is timed too; and a planar 400 m square
   of 10,000 tiny spheres whose clearance + track margin closes every gap: exit 3, proven
   (goal <= 5 s).
4. Issue 11's airspace goal: a 10 km x 10 km x 150 m scene with 1,000 polygon prisms
   (32 vertices) and 1,000 vertical cylinders (radius 10-50 m, ground to 20-250 m,
   clearance 5 m): default settings (goal <= 5 s on one core, feasible), n-PSO 100 x 100
   on the exact solids, the same n-PSO with each solid replaced by a sphere of its
   radius at the same place (per-zone speed of the solid kernel against the sphere
   kernel), and the user's path as processes: ``uavplan plan -o mission.plan`` then
   ``uavplan check`` of that file (0 unsafe legs: exit 0).
5. A 1 km city of 1,089 rectangular buildings (10-60 m tall, 2 m clearance), flown
   at 5 m (through the streets) and at 30 m (over the low ones).
6. Single solids in a 100 m box (a prism, a cylinder, a cylinder lower than the goal,
   three mixed shapes): the default planner's length against n-PSO's best of seeds 1-5.
7. Terrain (issue 17), the real SRTM3 tile ../shared/dem/N47E008.hgt: the 2 km Albis ridge
   crossing (missions/albis.json, Adliswil west over the ridge; goal <= 1 s whole process)
   and 15 km across the Zurich hills (Adliswil to Dübendorf; goal <= 5 s whole process):
   ``uavplan plan -o mission.plan`` as a process (wall and CPU seconds, best of 3), and the
   path's length against the fine-grid reference (scripts/terrain_grid.py: Dijkstra over
   columns and height levels keeping the same band; goal: within 2 %). Both again with
   narrower bands (Albis 30..120 m, Zurich 30..70 m) that the straight track cannot keep:
   plan-view detours (planning/terrain_detour.py).

Run: ``OPENBLAS_NUM_THREADS=1 python scripts/bench_speed.py`` (one core);
``--profile`` adds a cProfile of the case-10 plan.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.interpolate import splev, splprep

from uavplan.mission.export import export_mission
from uavplan.mission.settings import ExportSettings
from uavplan.planning.cost import segment_squared_distances
from uavplan.planning.planner import plan
from uavplan.planning.pso import VARIANTS, optimise
from uavplan.planning.swarm import DEFAULT_HANDLES, build_problem, default_samples
from uavplan.world.scenario import Scenario, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
CASE10 = Path(__file__).resolve().parents[1] / "missions" / "paper" / "case10.json"
REPEATS = 3  # the fast timings are the best of this many runs
RATIO_RUNS = 9  # alternating runs of each process for the default / n-PSO ratio
SCALE_COUNTS = (100, 300, 1000)
SCALE_SIDE = 5000.0  # m
SCALE_HEIGHT = 150.0  # m
AIRSPACE_SIDE = 10_000.0  # m
DENSE_KINDS = ("spheres", "tiny", "cluster")
SMALL_BOX = {"name": "solids", "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
             "bounds": {"min": [0, 0, 0], "max": [100, 100, 40]}, "start": [5, 5, 10],
             "goal": [95, 90, 20], "clearance": 1.0,
             "planner": {"particles": 30, "iterations": 40}}
SOLID_SCENES = {
    "prism": [{"shape": "prism", "polygon": [[40, 30], [65, 35], [60, 70], [35, 60]],
               "ceiling": 30}],
    "cylinder": [{"shape": "cylinder", "center": [50, 50], "radius": 15, "ceiling": 30}],
    "low cylinder": [{"shape": "cylinder", "center": [50, 50], "radius": 15, "ceiling": 12}],
    "mixed": [{"shape": "cylinder", "center": [50, 50], "radius": 12, "ceiling": 35},
              {"shape": "prism", "polygon": [[20, 20], [35, 22], [30, 40]], "floor": 5,
               "ceiling": 25},
              {"center": [70, 75, 15], "radius": 8}],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", action="store_true", help="cProfile the case-10 plan")
    parser.add_argument("--skip-loop", action="store_true", help="skip the slow per-particle loop")
    parser.add_argument("--terrain-only", action="store_true", help="only section 7 (terrain)")
    args = parser.parse_args()
    if args.terrain_only:
        terrain_section()
        return
    scenario = load_scenario(CASE10)
    plan(scenario, algorithm="npso", iterations=2)  # warm caches and imports
    print(f"case 10: {scenario.planner.particles} particles x {scenario.planner.iterations}"
          f" iterations, {scenario.nfz_count} NFZ, K = {DEFAULT_HANDLES} handles,"
          f" M = {default_samples(scenario)} samples")
    ours = _timed(lambda: plan(scenario, algorithm="npso"), REPEATS)
    print(f"  uavplan kernel     {ours:8.3f} s   (n-PSO, best of {REPEATS})")
    variants = {a: _timed(lambda a=a: plan(scenario, algorithm=a), REPEATS)
                for a in ("cpso", "wpso")}
    others = ", ".join(f"{a} {t:.3f} s" for a, t in variants.items())
    print(f"  same kernel, other variants: {others}; n-PSO / w-PSO {ours / variants['wpso']:.2f}")
    default = _timed(lambda: plan(scenario), REPEATS)
    print(f"  default (auto)     {default:8.3f} s   (best of {REPEATS})")
    _process_ratio()
    if not args.skip_loop:
        loop = _timed(lambda: per_particle_plan(scenario), 1)
        print(f"  per-particle loop  {loop:8.3f} s   {loop / ours:6.1f}x uavplan  (one run)")
    peer = _pyswarms_time(scenario)
    if peer is not None:
        print(f"  pyswarms gbest     {peer:8.3f} s   {peer / ours:6.1f}x uavplan"
              f"  (best of {REPEATS})")
    if args.profile:
        profiler = cProfile.Profile()
        profiler.runcall(plan, scenario, algorithm="npso")
        pstats.Stats(profiler).sort_stats("tottime").print_stats(8)
    print("scale: 5 km x 5 km x 150 m spheres, default settings (auto) and n-PSO 100 x 100")
    previous = None
    for count in SCALE_COUNTS:
        scene = scale_scene(count)
        took = _row(f"{count} auto", scene)
        if previous:
            print(f"    {took / previous[1]:4.1f}x time for {count / previous[0]:.1f}x NFZ")
        _row(f"{count} n-PSO", scene, algorithm="npso")
        previous = (count, took)
    print("10,000 NFZ in 400 m x 400 m x 80 m, default settings (auto)")
    for kind in DENSE_KINDS:
        _row(kind, dense_scene(kind), export=True)
    scene = walled_tiny_scene()
    began = time.perf_counter()
    walled = plan(scene, climb=False, landing=False)
    print(f"  walled     {time.perf_counter() - began:7.3f} s  planar, 10,000 tiny spheres,"
          f" clearance 2 m + 1.5 m track margin closing every gap (goal <= 5 s, proven):"
          f" exit 3 {'proven' if 'exists' in walled.reason else 'UNPROVEN'}")
    print("airspace: 10 km x 10 km x 150 m, 1,000 prisms (32 vertices) + 1,000 cylinders")
    scene = airspace_scene()
    print(f"  straight line {np.linalg.norm(scene.goal - scene.start):.1f} m (no path is shorter)")
    _row("default", scene, export=True)
    _row("n-PSO", scene, algorithm="npso")
    _row("as spheres", airspace_scene(solids=False), algorithm="npso")
    _mission_row(scene)
    print("city: 1 km x 1 km x 100 m, 1,089 buildings (12-20 m, 10-60 m tall), 2 m clearance")
    for z in (5.0, 30.0):
        _row(f"at {z:g} m", city_scene(z), export=True)
    print("solids: default (auto) against n-PSO's best of seeds 1-5, 100 m x 100 m x 40 m")
    for label, zones in SOLID_SCENES.items():
        scene = parse_scenario({**SMALL_BOX, "nfz": zones}, source=f"<{label}>")
        auto = plan(scene)
        swarm = min((plan(scene, algorithm="npso", seed=k) for k in range(1, 6)),
                    key=lambda r: r.length if r.feasible else float("inf"))
        print(f"  {label:14s} auto {auto.length:7.2f} m ({auto.wall_time:.3f} s)"
              f"  n-PSO {swarm.length:7.2f} m  auto / n-PSO {auto.length / swarm.length:.4f}")
    terrain_section()


ZURICH_15KM = {  # Adliswil (47.31 N, 8.524 E) north-east over the Zurich hills to Dübendorf
    "name": "zurich-15km", "origin": {"lat": 47.355, "lon": 8.592, "alt": 500.0},
    "bounds": {"min": [-6000, -6000, -200], "max": [6000, 6000, 600]},
    "start": [-5000, -4500, 10], "goal": [5200, 5000, 10], "clearance": 2.0,
    "terrain": {"files": [str(ROOT.parent / "shared" / "dem" / "N47E008.hgt")],
                "min_agl": 30, "max_agl": 150}}


def terrain_section() -> None:
    """Section 7: terrain plans as processes, and their lengths against the grid."""
    import resource

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from terrain_grid import grid_length

    print("terrain: SRTM3 N47E008.hgt, band 30..150 m above ground unless given, whole"
          " process (uavplan plan -o mission.plan), best of 3")
    with tempfile.TemporaryDirectory() as folder:
        albis = json.loads((ROOT / "missions" / "albis.json").read_text())
        albis["terrain"]["files"] = [str(ROOT.parent / "shared" / "dem" / "N47E008.hgt")]

        def scene(name: str, data: dict, max_agl: float) -> Path:
            path = Path(folder) / f"{name}.json"
            path.write_text(json.dumps({**data, "terrain": {**data["terrain"],
                                                            "max_agl": max_agl}}))
            return path

        scenes = [("albis 2 km", ROOT / "missions" / "albis.json", 1.0, (12.5, 2.5, 300.0)),
                  ("zurich 15 km", scene("zurich", ZURICH_15KM, 150), 5.0, (50.0, 5.0, 600.0)),
                  ("albis 30..120", scene("albis-120", albis, 120), 1.0, (12.5, 2.5, 390.0)),
                  ("zurich 30..70", scene("zurich-70", ZURICH_15KM, 70), 5.0,
                   (25.0, 5.0, 700.0))]
        for label, path, goal, grid in scenes:
            best_wall, best_cpu = float("inf"), float("inf")
            for _ in range(3):
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                began = time.perf_counter()
                done = subprocess.run([sys.executable, "-m", "uavplan", "plan", str(path), "-q",
                                       "-o", str(Path(folder) / "m.plan")], check=False)
                wall = time.perf_counter() - began
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
                best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
            scene = load_scenario(path)
            result = plan(scene)
            began = time.perf_counter()
            reference = grid_length(scene, *grid)
            grid_time = time.perf_counter() - began
            versus = (f"{reference:.1f} m in {grid_time:.0f} s: ours / grid"
                      f" {result.length / reference:.4f}" if np.isfinite(reference)
                      else f"finds none in {grid_time:.0f} s")
            print(f"  {label:13s} exit {done.returncode}  process {best_wall:.2f} s wall,"
                  f" {best_cpu:.2f} s CPU (goal <= {goal:g} s)  plan {result.wall_time:.3f} s"
                  f"  {'feasible' if result.feasible else 'INFEASIBLE'} ({result.curve})"
                  f"  length {result.length:.1f} m; grid ({grid[0]:g} m, {grid[1]:g} m levels)"
                  f" {versus}")


def _process_cpu(args: list[str], env: dict[str, str] | None = None) -> float:
    """CPU seconds (user + system) of one whole ``uavplan ARGS`` process, imports included."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "uavplan", *args], capture_output=True, check=False,
                   env={**(os.environ if env is None else env), "OPENBLAS_NUM_THREADS": "1"})
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _process_ratio() -> None:
    """Issue 16's goal, as processes: the default ``uavplan plan`` of case 10 (a path, no
    mission file) against the paper's n-PSO at 200 x 150, whole-process CPU (goal: ratio
    <= 0.25). The two run alternately, :data:`RATIO_RUNS` times each, so both see the same
    machine; the ratio of the best runs and of the medians are printed. Measured as this
    shell runs them, and again with Python's bytecode cached (as ``pip install`` leaves a
    package): with ``PYTHONDONTWRITEBYTECODE`` set, every process compiles every uavplan
    module it imports."""
    default_args = ["plan", str(CASE10), "-q"]
    swarm_args = ["plan", str(CASE10), "-q", "-a", "npso", "--particles", "200",
                  "--iterations", "150"]
    flag = os.environ.get("PYTHONDONTWRITEBYTECODE")
    with tempfile.TemporaryDirectory() as cache:
        cached = {key: value for key, value in os.environ.items()
                  if key != "PYTHONDONTWRITEBYTECODE"} | {"PYTHONPYCACHEPREFIX": cache}
        _process_cpu(default_args, cached)  # compile once into the cache
        _process_cpu(swarm_args, cached)
        shell = f"as this shell runs it{f' (PYTHONDONTWRITEBYTECODE={flag})' if flag else ''}"
        for label, env in ((shell, None), ("bytecode cached", cached)):
            runs = [(_process_cpu(default_args, env), _process_cpu(swarm_args, env))
                    for _ in range(RATIO_RUNS)]
            default, swarm = (np.array(side) for side in zip(*runs, strict=True))
            best, median = default.min() / swarm.min(), np.median(default) / np.median(swarm)
            print(f"  processes, {label}: uavplan plan {default.min():.3f} s CPU best,"
                  f" {np.median(default):.3f} median; -a npso 200 x 150 {swarm.min():.3f} best,"
                  f" {np.median(swarm):.3f} median; default / n-PSO {best:.3f} best,"
                  f" {median:.3f} median (goal <= 0.25)")


def _row(label: str, scene: Scenario, export: bool = False, **options) -> float:
    """Plan ``scene`` once and print a row (time, feasibility, length, clearance; with
    ``export``, the mission export's time); returns the plan's wall time, s."""
    began = time.perf_counter()
    result = plan(scene, **options)
    took = time.perf_counter() - began
    line = (f"  {label:10s} {took:7.3f} s  {'feasible' if result.feasible else 'INFEASIBLE'}"
            f"  length {result.length:8.1f} m  min clearance {result.min_clearance:6.2f} m"
            f"  ({result.algorithm}, {result.curve})")
    if export and result.feasible:
        began = time.perf_counter()
        exported = export_mission(result.path, scene, ExportSettings())
        line += (f"; export {time.perf_counter() - began:.3f} s,"
                 f" {len(exported.mission.items)} items")
    print(line)
    return took


def _mission_row(scene: Scenario) -> None:
    """The user's path, as processes: ``uavplan plan -o .plan`` (ArduPilot track margin),
    then ``uavplan check`` of the written file; wall times and exit codes."""
    with tempfile.TemporaryDirectory() as folder:
        data, mission = Path(folder) / "scene.json", Path(folder) / "mission.plan"
        data.write_text(json.dumps(scene.to_dict()))
        timings = []
        for args in (["plan", str(data), "-q", "-o", str(mission)],
                     ["check", str(mission), str(data)]):
            began = time.perf_counter()
            run = subprocess.run([sys.executable, "-m", "uavplan", *args], capture_output=True,
                                 text=True, check=False)
            timings.append(f"uavplan {args[0]} {time.perf_counter() - began:.2f} s exit"
                           f" {run.returncode}")
        print(f"  mission    {'; '.join(timings)}; {run.stdout.strip().splitlines()[-1]}")


def airspace_scene(count: int = 1000, seed: int = 7, solids: bool = True) -> Scenario:
    """``count`` seeded prisms (32 vertices) and ``count`` cylinders, radius 10-50 m, from
    the ground to 20-250 m, in a 10 km x 10 km x 150 m box; with ``solids`` False each is
    a sphere of its radius centred at half its ceiling's height instead."""
    side, height = AIRSPACE_SIDE, SCALE_HEIGHT
    rng = np.random.default_rng([seed, count])
    start, goal = np.array([100.0, 100.0, 30.0]), np.array([side - 100, side - 100, 60.0])

    def placed(n: int) -> tuple[np.ndarray, np.ndarray]:
        xy, r = rng.uniform(0, side, (n, 2)), rng.uniform(10.0, 50.0, n)

        def bad(xy: np.ndarray) -> np.ndarray:
            return ((np.linalg.norm(xy - start[:2], axis=1) < r + 30)
                    | (np.linalg.norm(xy - goal[:2], axis=1) < r + 30))

        while bad(xy).any():
            xy[bad(xy)] = rng.uniform(0, side, (int(bad(xy).sum()), 2))
        return xy, r

    nfz = []
    xy, r = placed(count)
    for c, radius, top in zip(xy, r, rng.uniform(20.0, 250.0, count), strict=True):
        nfz.append({"shape": "cylinder", "center": c.tolist(), "radius": float(radius),
                    "ceiling": float(top)} if solids else
                   {"center": [*c.tolist(), top / 2], "radius": float(radius)})
    xy, r = placed(count)
    for c, radius, top in zip(xy, r, rng.uniform(20.0, 250.0, count), strict=True):
        angle = np.sort(rng.uniform(0, 2 * np.pi, 32))
        reach = radius * rng.uniform(0.6, 1.0, 32)
        polygon = c + np.column_stack([reach * np.cos(angle), reach * np.sin(angle)])
        nfz.append({"shape": "prism", "polygon": polygon.tolist(), "ceiling": float(top)}
                   if solids else {"center": [*c.tolist(), top / 2], "radius": float(radius)})
    return parse_scenario({
        "name": f"airspace-{2 * count}",
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [0, 0, 0], "max": [side, side, height]},
        "start": start.tolist(), "goal": goal.tolist(), "nfz": nfz, "clearance": 5.0,
    }, source=f"<airspace-{2 * count}>")


def walled_tiny_scene(count: int = 10_000, seed: int = 3) -> Scenario:
    """Issue 15: a planar 400 m square of ``count`` spheres of 2-10 cm, 2 m clearance + the
    1.5 m track margin (ArduPilot's): the inflated discs (about 4 m apart) close every
    gap, so no path exists; none within 8 m of start and goal."""
    from uavplan.world.track_margin import with_track_margin

    rng = np.random.default_rng(seed)
    centers = np.column_stack([rng.uniform(0, 400, count), rng.uniform(0, 400, count),
                               np.full(count, 40.0)])
    radii = rng.uniform(0.02, 0.10, count)
    far = ((np.hypot(centers[:, 0] - 5, centers[:, 1] - 5) > 8)
           & (np.hypot(centers[:, 0] - 395, centers[:, 1] - 395) > 8))
    data = {"name": "walled tiny", "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
            "bounds": {"min": [0, 0, 40], "max": [400, 400, 40]}, "start": [5, 5, 40],
            "goal": [395, 395, 40], "clearance": 2.0,
            "nfz": [{"center": c.tolist(), "radius": float(r)}
                    for c, r in zip(centers[far], radii[far], strict=True)]}
    return with_track_margin(parse_scenario(data), 1.5)


def city_scene(altitude: float, seed: int = 4) -> Scenario:
    """A seeded 1 km city: a 33 x 33 grid of rectangular prisms 12-20 m wide and 10-60 m
    tall every 30 m, start and goal at opposite corners at ``altitude`` m."""
    rng = np.random.default_rng(seed)
    nfz = []
    for i in range(33):
        for j in range(33):
            x, y = 15 + 30 * i, 15 + 30 * j
            w, h = rng.uniform(12, 20, 2)
            nfz.append({"shape": "prism", "ceiling": float(rng.uniform(10, 60)),
                        "polygon": [[x, y], [x + w, y], [x + w, y + h], [x, y + h]]})
    return parse_scenario({
        "name": "city", "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [0, 0, 0], "max": [1000, 1000, 100]},
        "start": [5, 5, altitude], "goal": [995, 990, altitude], "nfz": nfz,
        "clearance": 2.0,
    }, source="<city>")


def dense_scene(kind: str, count: int = 10_000, seed: int = 3) -> Scenario:
    """10,000 seeded spheres in a 400 m scene: ``spheres`` (radius 0.5-2 m, clearance 1 m),
    ``tiny`` (2-10 cm, clearance 0.5 m) or ``cluster`` (tiny, in a 20 m cube mid-route).

    Zones keep clear of start and goal and of the climb and landing columns above them.
    """
    rng = np.random.default_rng([seed, count, DENSE_KINDS.index(kind)])
    size = np.array([400.0, 400.0, 80.0])
    start, goal = np.array([20.0, 20.0, 10.0]), np.array([380.0, 370.0, 20.0])
    clearance = 1.0 if kind == "spheres" else 0.5
    low, high = (0.5, 2.0) if kind == "spheres" else (0.02, 0.1)
    box = (np.array([190.0, 185.0, 5.0]), np.array([210.0, 205.0, 25.0])) if kind == "cluster" \
        else (np.zeros(3), size)
    radii = rng.uniform(low, high, count)
    centers = rng.uniform(*box, (count, 3))

    def blocking(c: np.ndarray, r: np.ndarray) -> np.ndarray:
        bad = np.zeros(len(c), dtype=bool)
        for p in (start, goal):
            reach = r + clearance + 1.0
            bad |= np.linalg.norm(c - p, axis=1) < reach
            bad |= (np.linalg.norm(c[:, :2] - p[:2], axis=1) < reach) & (c[:, 2] < p[2] + reach)
        return bad

    bad = blocking(centers, radii)
    while bad.any():
        centers[bad] = rng.uniform(*box, (int(bad.sum()), 3))
        bad = blocking(centers, radii)
    return parse_scenario({
        "name": f"dense-{kind}",
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [0, 0, 0], "max": size.tolist()},
        "start": start.tolist(), "goal": goal.tolist(),
        "nfz": [{"center": c.tolist(), "radius": float(r)}
                for c, r in zip(centers, radii, strict=True)],
        "clearance": clearance,
    }, source=f"<dense-{kind}>")


def per_particle_plan(scenario: Scenario) -> float:
    """n-PSO with a cost evaluated one particle at a time through splprep; best cost, m."""
    samples = default_samples(scenario)
    problem = build_problem(scenario, DEFAULT_HANDLES, samples)
    axes = problem.free_axes
    cost = problem.cost
    u = np.linspace(0.0, 1.0, samples)

    def one_by_one(x: np.ndarray) -> np.ndarray:
        out = np.empty(len(x))
        for i, nodes in enumerate(problem.nodes(x)):
            with warnings.catch_warnings():  # FITPACK notes when it stops short of fp = s
                warnings.simplefilter("ignore", RuntimeWarning)
                tck, _ = splprep(list(nodes[:, axes].T), s=0.2, k=3, quiet=1)
            path = np.repeat(nodes[:1], samples, axis=0)
            path[:, axes] = np.column_stack(splev(u, tck))
            length = np.sqrt((np.diff(path, axis=0) ** 2).sum(axis=1)).sum()
            dist = np.sqrt(segment_squared_distances(path[:-1], path[1:], cost.centers))
            depth = np.maximum(0.0, 1.0 - dist / cost.radii).sum()
            low = np.maximum(cost.bounds_min - path, 0.0)
            high = np.maximum(path - cost.bounds_max, 0.0)
            extent = np.maximum(cost.bounds_max - cost.bounds_min, 1.0)
            out[i] = length + cost.scale * (depth + ((low + high) / extent).sum())
        return out

    settings = scenario.planner
    result = optimise(one_by_one, problem.lower, problem.upper, VARIANTS["npso"],
                      settings.particles, settings.iterations, np.random.default_rng(1))
    return result.best_cost


def scale_scene(count: int, seed: int = 5) -> Scenario:
    """A seeded 5 km square scene with ``count`` spheres (radius 20-80 m) at 0-120 m altitude."""
    rng = np.random.default_rng([seed, count])
    start, goal = np.array([100.0, 100.0, 30.0]), np.array([4900.0, 4900.0, 60.0])
    centers = np.column_stack([rng.uniform(0, SCALE_SIDE, (count, 2)),
                               rng.uniform(0, 120.0, count)])
    radii = rng.uniform(20.0, 80.0, count)
    keep = (np.linalg.norm(centers - start, axis=1) > radii + 20) & \
        (np.linalg.norm(centers - goal, axis=1) > radii + 20)
    while not keep.all():  # redraw zones on start or goal
        centers[~keep, :2] = rng.uniform(0, SCALE_SIDE, (int((~keep).sum()), 2))
        keep = (np.linalg.norm(centers - start, axis=1) > radii + 20) & \
            (np.linalg.norm(centers - goal, axis=1) > radii + 20)
    return parse_scenario({
        "name": f"scale-{count}",
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [0, 0, 0], "max": [SCALE_SIDE, SCALE_SIDE, SCALE_HEIGHT]},
        "start": start.tolist(), "goal": goal.tolist(),
        "nfz": [{"center": c.tolist(), "radius": float(r)}
                for c, r in zip(centers, radii, strict=True)],
        "clearance": 5.0,
    }, source=f"<scale-{count}>")


def _pyswarms_time(scenario: Scenario) -> float | None:
    try:
        import pyswarms
    except ImportError as err:
        print(f"  pyswarms           not installed ({err}); pip install '.[bench]'")
        return None
    settings = scenario.planner

    def run() -> None:
        problem = build_problem(scenario, DEFAULT_HANDLES, default_samples(scenario))
        np.random.seed(1)
        optimiser = pyswarms.single.GlobalBestPSO(
            n_particles=settings.particles, dimensions=len(problem.lower),
            options={"c1": 1.49618, "c2": 1.49618, "w": 0.7298},
            bounds=(problem.lower, problem.upper))
        optimiser.optimize(problem, iters=settings.iterations, verbose=False)

    return _timed(run, REPEATS)


def _timed(work, repeats: int) -> float:
    """Shortest wall time (s) of ``repeats`` calls of ``work``."""
    best = float("inf")
    for _ in range(repeats):
        began = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - began)
    return best


if __name__ == "__main__":
    main()
