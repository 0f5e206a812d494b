"""Measure the default pipeline (``auto``) on the 20 paper cases: issue 10's goals.

    OPENBLAS_NUM_THREADS=1 python scripts/bench_default.py [--seeds 10] [--no-ompl]

Per case and seed: the default plan's length (planar: over the exact optimum of
:func:`uavplan.planning.exact.planar_optimum`, zones + clearance), feasibility and in-process wall
time; in 3D, OMPL BIT* (the bench extra) given the same wall time on that seed. Then the
whole-process time of ``uavplan plan`` on case 10 and missions/irchel-park.json (median
of 5). Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from uavplan.bench.peers import BITSTAR_AT_AUTO, run_peer
from uavplan.bench.runner import Case, RunSpec
from uavplan.planning.exact import planar_optimum
from uavplan.planning.planner import plan
from uavplan.world.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--no-ompl", action="store_true")
    args = parser.parse_args()
    seeds = range(1, args.seeds + 1)
    print("| case | optimum m | auto median m | median / optimum | feasible | median s"
          " | BIT* at auto's time median m (solved) | auto / BIT* |")
    print("|---|---|---|---|---|---|---|---|")
    for number in range(1, 11):
        for suffix in ("", "-3d"):
            path = ROOT / "missions" / "paper" / f"case{number:02d}{suffix}.json"
            scenario = load_scenario(path)
            optimum = planar_optimum(scenario).length if scenario.planar else float("nan")
            lengths, feasible, times, bit = [], 0, [], []
            for seed in seeds:
                result = plan(scenario, seed=seed)
                feasible += result.feasible
                times.append(result.wall_time)
                if result.feasible:
                    lengths.append(result.length)
                if not scenario.planar and not args.no_ompl:
                    case = Case(number, "3d", path)
                    spec = RunSpec(case, BITSTAR_AT_AUTO, seed,
                                   budget=max(round(result.wall_time, 3), 0.001))
                    record = run_peer(scenario, spec)
                    if record["feasible"]:
                        bit.append(record["length"])
            median = float(np.median(lengths)) if lengths else float("nan")
            bit_median = float(np.median(bit)) if bit else float("nan")
            ratio = f"{median / optimum:.4f}" if scenario.planar else "—"
            shown_bit = (f"{bit_median:.3f} ({len(bit)}/{len(seeds)})"
                         if not scenario.planar and not args.no_ompl else "—")
            vs_bit = f"{median / bit_median:.3f}" if bit else "—"
            print(f"| case{number:02d}{suffix} | {optimum:.3f} | {median:.3f} | {ratio} |"
                  f" {feasible}/{len(seeds)} | {np.median(times):.3f} | {shown_bit} | {vs_bit} |")
    print()
    print("| whole process, `uavplan plan X -q` | median of 5 s |")
    print("|---|---|")
    for name in ("missions/paper/case10.json", "missions/paper/case10-3d.json",
                 "missions/irchel-park.json"):
        runs = []
        for _ in range(5):
            began = time.perf_counter()
            subprocess.run([sys.executable, "-m", "uavplan", "plan", name, "-q"], cwd=ROOT,
                           check=True)
            runs.append(time.perf_counter() - began)
        print(f"| {name} | {np.median(runs):.2f} |")


if __name__ == "__main__":
    main()
