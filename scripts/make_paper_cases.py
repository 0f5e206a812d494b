"""Generate the ten test cases of the paper's Table 1 as scenario files.

Writes ``missions/paper/caseNN.json`` (planar, like the paper) and a 3D twin
``caseNN-3d.json`` for NN = 01..10. Search space L x L m with L = 20, 40, 60,
80, 100 and 9, 15, 20, 30, 40 NFZ; odd cases use 100 particles x 100
iterations, even cases 200 x 150 (Table 1). Cases 2k-1 and 2k share their
geometry, as in the paper, and differ only in the swarm settings.

Geometry (seeded, ``--seed``, default 2021):

* start (0.05 L, 0.05 L), goal (0.95 L, 0.95 L) at altitude z0;
* one "blocker" zone of radius 0.12 L .. 0.15 L centred on the midpoint of the
  straight line, so the straight line is never feasible;
* the other zones are drawn uniformly, radius 0.03 L .. 0.08 L, rejecting zones
  that overlap another zone, come within (radius + clearance + 0.05 L) of start
  or goal, or leave a zone's centre outside the box;
* the layout is kept only if the straight line crosses at least three inflated
  zones (so no small dodge solves it) and start and goal are connected through
  free space (zones inflated by clearance + 0.1 m) on a grid of 0.01 L cells;
  otherwise it is redrawn.

The 3D twin has the same zones in x, y and radius, bounds 0 .. 0.5 L in height,
start and goal at z = 0.15 L and 0.35 L. Zones that cross the planar straight
line sit at that line's altitude (+- 0.3 radius), so the 3D line is blocked by
them too; the others are at altitudes uniform in [0, 0.5 L]. Connectivity is
checked the same way on a voxel grid.

Run ``python scripts/make_paper_cases.py`` to regenerate (same seed, same files).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy import ndimage

SIZES = (20, 40, 60, 80, 100)  # m, Table 1 search-space side
NFZ_COUNTS = (9, 15, 20, 30, 40)
SWARMS = ((100, 100), (200, 150))  # (particles, iterations) for odd, even cases
ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
PLANE_ALTITUDE = 10.0  # m, z of the planar cases
CLEARANCE_FRACTION = 0.01  # clearance = 0.01 L
GRID_FRACTION = 0.01  # feasibility grid cell = 0.01 L
SLACK = 0.1  # m, the planner's own margin (planner.PLANNING_MARGIN)
LINE_HITS = 3  # zones the straight line must cross


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2021, help="layout seed [2021]")
    parser.add_argument("--out", type=Path, default=Path("missions/paper"), help="folder")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for index, size in enumerate(SIZES):
        rng = np.random.default_rng([args.seed, size])
        flat, tall = make_layouts(rng, float(size), NFZ_COUNTS[index])
        for parity, (particles, iterations) in enumerate(SWARMS):
            case = 2 * index + parity + 1
            for suffix, scene in (("", flat), ("-3d", tall)):
                name = f"case{case:02d}{suffix}"
                planner = {"algorithm": "auto", "particles": particles,
                           "iterations": iterations, "seed": 1}
                data = {"name": f"paper-{name}", "origin": ORIGIN, **scene, "planner": planner}
                (args.out / f"{name}.json").write_text(json.dumps(data, indent=1) + "\n")
                print(f"wrote {args.out / name}.json: {size} m, {len(scene['nfz'])} NFZ,"
                      f" {particles} particles x {iterations} iterations")


def make_layouts(rng: np.random.Generator, size: float, count: int) -> tuple[dict, dict]:
    """Planar and 3D scene dicts (bounds, start, goal, nfz, clearance) of side ``size`` m."""
    clearance = CLEARANCE_FRACTION * size
    height = 0.5 * size
    while True:
        xy, radii = _draw_circles(rng, size, count, clearance)
        start, goal = np.full(2, 0.05 * size), np.full(2, 0.95 * size)
        along, gap = _line_offsets(xy, start, goal)
        on_line = gap < radii + clearance
        if on_line.sum() < LINE_HITS:
            continue
        line_z = (0.15 + 0.2 * np.clip(along, 0.0, 1.0)) * size
        altitudes = rng.uniform(0.0, height, count)
        jitter = rng.uniform(-0.3, 0.3, on_line.sum()) * radii[on_line]
        altitudes[on_line] = line_z[on_line] + jitter
        flat = _scene(size, 0.0, xy, radii, np.full(count, PLANE_ALTITUDE), clearance)
        tall = _scene(size, height, xy, radii, altitudes, clearance)
        if _connected(flat) and _connected(tall):
            return flat, tall


def _line_offsets(xy, start, goal) -> tuple[np.ndarray, np.ndarray]:
    """Fraction along start->goal of each centre's foot point, and its distance (m) to it."""
    d = goal - start
    along = (xy - start) @ d / (d @ d)
    foot = start + np.clip(along, 0.0, 1.0)[:, None] * d
    return along, np.linalg.norm(xy - foot, axis=1)


def _draw_circles(rng, size, count, clearance) -> tuple[np.ndarray, np.ndarray]:
    start, goal = np.full(2, 0.05 * size), np.full(2, 0.95 * size)
    centers = [(start + goal) / 2]
    radii = [rng.uniform(0.12, 0.15) * size]
    while len(centers) < count:
        c = rng.uniform(0.0, size, 2)
        r = rng.uniform(0.03, 0.08) * size
        keep_off = r + clearance + 0.05 * size
        if min(np.linalg.norm(c - start), np.linalg.norm(c - goal)) < keep_off:
            continue
        gaps = np.linalg.norm(np.array(centers) - c, axis=1) - np.array(radii) - r
        if gaps.min() < 0:
            continue
        centers.append(c)
        radii.append(r)
    return np.array(centers), np.array(radii)


def _scene(size, height, xy, radii, altitudes, clearance) -> dict:
    z0 = PLANE_ALTITUDE if height == 0 else 0.15 * size
    z1 = PLANE_ALTITUDE if height == 0 else 0.35 * size
    bottom = PLANE_ALTITUDE if height == 0 else 0.0
    top = PLANE_ALTITUDE if height == 0 else height
    return {
        "bounds": {"min": [0.0, 0.0, bottom], "max": [size, size, top]},
        "start": [round(0.05 * size, 3), round(0.05 * size, 3), round(z0, 3)],
        "goal": [round(0.95 * size, 3), round(0.95 * size, 3), round(z1, 3)],
        "nfz": [
            {"center": [round(x, 3), round(y, 3), round(z, 3)], "radius": round(r, 3)}
            for (x, y), z, r in zip(xy, altitudes, radii, strict=True)
        ],
        "clearance": round(clearance, 3),
    }


def _connected(scene: dict) -> bool:
    """True if start and goal share a free component of a grid of the inflated zones."""
    lo, hi = np.array(scene["bounds"]["min"]), np.array(scene["bounds"]["max"])
    cell = GRID_FRACTION * (hi[0] - lo[0])
    axes = [
        np.arange(a, b + cell / 2, cell) if b > a else np.array([a])
        for a, b in zip(lo, hi, strict=True)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    free = np.ones(grid.shape[:3], dtype=bool)
    for zone in scene["nfz"]:
        reach = zone["radius"] + scene["clearance"] + SLACK
        free &= ((grid - zone["center"]) ** 2).sum(axis=-1) > reach**2
    labels, _ = ndimage.label(free)
    ends = [tuple(np.rint((np.array(scene[k]) - lo) / cell).astype(int)) for k in ("start", "goal")]
    ends = [tuple(min(i, s - 1) for i, s in zip(e, free.shape, strict=True)) for e in ends]
    return bool(labels[ends[0]] and labels[ends[0]] == labels[ends[1]])


if __name__ == "__main__":
    main()
