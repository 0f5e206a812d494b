"""Evidence for the planner's defaults: handle count K and sample count M.

Plans seeded random scenes (400 x 400 x 80 m, 45 NFZ, the kind the README
promises to handle) or the given scenario files for several K and M and prints,
per setting, the feasible fraction, the mean path length and the mean time per
plan.

    python scripts/choose_handles_samples.py [--scenes 4] [--seeds 3] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from scenes import random_scene  # noqa: E402

from uavplan import load_scenario, parse_scenario, plan  # noqa: E402
from uavplan.planning.swarm import default_samples  # noqa: E402


def sweep(scenes: list, seeds: int, handles: list[int], samples: list[int | None]) -> None:
    print(f"{'K':>3} {'M':>6} {'feasible':>9} {'length m':>9} {'time s':>7}")
    for m in samples:
        for k in handles:
            rows = [plan(s, handles=k, samples=m, seed=seed)
                    for s in scenes for seed in range(1, seeds + 1)]
            ok = [r for r in rows if r.feasible]
            length = statistics.mean(r.length for r in ok) if ok else float("nan")
            label = "auto" if m is None else str(m)
            print(f"{k:>3} {label:>6} {len(ok):>4}/{len(rows):<4} {length:9.1f}"
                  f" {statistics.mean(r.wall_time for r in rows):7.2f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=4)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--handles", default="2,3,4,5,6,8", help="K values, comma separated")
    parser.add_argument("scenarios", nargs="*", type=Path, help="scenario files [random scenes]")
    args = parser.parse_args()
    if args.scenarios:
        scenes = [load_scenario(p) for p in args.scenarios]
    else:
        scenes = [parse_scenario(random_scene(100 + i)) for i in range(args.scenes)]
    print("auto M per scene:", [default_samples(s) for s in scenes])
    sweep(scenes, args.seeds, [int(k) for k in args.handles.split(",")], [None])
    sweep(scenes, args.seeds, [5], [30, 50, 100, 200])


if __name__ == "__main__":
    main()
