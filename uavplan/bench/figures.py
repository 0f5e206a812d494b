"""PNG figures of the benchmark, after the paper's Figs. 1-5 (matplotlib, the ``plot`` extra).

Each function writes one file into ``folder`` and returns its name, or ``None``
when the records lack what it needs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..world.scenario import load_scenario
from .report import LABELS
from .stats import Record, group

COLOURS = {
    "cpso": "tab:blue", "wpso": "tab:orange", "npso": "tab:green",
    "pyswarms-gbest": "tab:purple", "pyswarms-lbest": "tab:pink",
    "ompl-rrtstar": "tab:gray", "ompl-bitstar": "tab:brown",
}
SWARMS = ("cpso", "wpso", "npso")


def write_all(records: list[Record], folder: Path, cases: dict[str, Path]) -> list[str]:
    """Write every figure the records allow; ``cases`` maps case names to scenario files."""
    import matplotlib

    matplotlib.use("Agg")
    planar = _largest(records, "2d")
    tall = _largest(records, "3d")
    made = [
        path_2d(records, folder, planar, cases) if planar else None,
        convergence(records, folder, planar or tall),
        diversity(records, folder, planar or tall),
        time_cost(records, folder),
        path_3d(records, folder, tall, cases) if tall else None,
    ]
    return [name for name in made if name]


def path_2d(records: list[Record], folder: Path, case: str, cases: dict[str, Path]) -> str:
    """Fig. 1: every algorithm's path of the first seed over the NFZ circles."""
    import matplotlib.pyplot as plt

    scenario = load_scenario(cases[case])
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    for c, r in zip(scenario.nfz_centers, scenario.nfz_radii, strict=True):
        ax.add_patch(plt.Circle(c[:2], r, color="tab:red", alpha=0.35, lw=0))
        ax.add_patch(plt.Circle(c[:2], r + scenario.clearance, fill=False, ls=":", lw=0.6,
                                color="tab:red"))
    for algorithm, runs in _first_seed_runs(records, case).items():
        path = np.array(runs["path"])
        ax.plot(path[:, 0], path[:, 1], color=COLOURS.get(algorithm), lw=1.4,
                label=f"{LABELS.get(algorithm, algorithm)} ({runs['length']:.1f} m)")
    ax.plot(*scenario.start[:2], "ks")
    ax.plot(*scenario.goal[:2], "k*", ms=12)
    ax.set(xlim=(scenario.bounds_min[0], scenario.bounds_max[0]),
           ylim=(scenario.bounds_min[1], scenario.bounds_max[1]), aspect="equal",
           xlabel="x east, m", ylabel="y north, m",
           title=f"Fig. 1 analogue: paths in {case} (seed {_first_seed(records, case)})")
    ax.legend(fontsize=7, loc="lower right")
    return _save(fig, folder, "fig1-path-2d.png")


def convergence(records: list[Record], folder: Path, case: str | None) -> str | None:
    """Fig. 2: median best cost vs iteration over seeds, for each swarm."""
    return _history(records, folder, case, "best_cost_history", "best cost F, m (median)",
                    "Fig. 2 analogue: convergence", "fig2-convergence.png")


def diversity(records: list[Record], folder: Path, case: str | None) -> str | None:
    """Fig. 3: mean diversity (eq. 14) vs iteration over seeds, for each swarm."""
    return _history(records, folder, case, "diversity_history", "diversity, m (mean)",
                    "Fig. 3 analogue: diversity", "fig3-diversity.png")


def time_cost(records: list[Record], folder: Path) -> str | None:
    """Fig. 4: mean wall time per run, per planar case (or 3D if none) and swarm."""
    import matplotlib.pyplot as plt

    groups = group(records)
    dims = "2d" if any(r["dims"] == "2d" for r in records) else "3d"
    names = sorted({r["case"] for r in records if r["dims"] == dims})
    shown = [a for a in SWARMS if any((n, a) in groups for n in names)]
    if not names or not shown:
        return None
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / len(shown)
    for i, algorithm in enumerate(shown):
        means = [np.mean([r["wall_time"] for r in groups.get((n, algorithm), [])] or [np.nan])
                 for n in names]
        ax.bar(np.arange(len(names)) + i * width, means, width, color=COLOURS[algorithm],
               label=LABELS[algorithm])
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, rotation=45)
    ax.set(ylabel="wall time per run, s", title="Fig. 4 analogue: time cost")
    ax.legend()
    return _save(fig, folder, "fig4-time.png")


def path_3d(records: list[Record], folder: Path, case: str, cases: dict[str, Path]) -> str:
    """Fig. 5: the 3D paths of the first seed among the NFZ spheres."""
    import matplotlib.pyplot as plt

    scenario = load_scenario(cases[case])
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 16), np.linspace(0, np.pi, 9))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    for c, r in zip(scenario.nfz_centers, scenario.nfz_radii, strict=True):
        x, y, z = (c[:, None, None] + r * sphere)
        ax.plot_surface(x, y, np.clip(z, scenario.bounds_min[2], scenario.bounds_max[2]),
                        color="tab:red", alpha=0.25, lw=0)
    for algorithm, run in _first_seed_runs(records, case).items():
        path = np.array(run["path"])
        ax.plot(*path.T, color=COLOURS.get(algorithm), lw=1.6,
                label=f"{LABELS.get(algorithm, algorithm)} ({run['length']:.1f} m)")
    ax.scatter(*scenario.start, color="k", marker="s")
    ax.scatter(*scenario.goal, color="k", marker="*", s=80)
    ax.set(xlim=(scenario.bounds_min[0], scenario.bounds_max[0]),
           ylim=(scenario.bounds_min[1], scenario.bounds_max[1]),
           zlim=(scenario.bounds_min[2], scenario.bounds_max[2]),
           xlabel="x, m", ylabel="y, m", zlabel="z, m",
           title=f"Fig. 5 analogue: 3D paths in {case}")
    ax.set_box_aspect(scenario.bounds_max - scenario.bounds_min)
    ax.legend(fontsize=7, loc="upper left")
    return _save(fig, folder, "fig5-path-3d.png")


def _history(records, folder, case, field, ylabel, title, name) -> str | None:
    import matplotlib.pyplot as plt

    if case is None:
        return None
    groups = group(records)
    fig, ax = plt.subplots(figsize=(7, 4))
    drawn = []
    for algorithm in SWARMS:
        runs = groups.get((case, algorithm), [])
        if not runs:
            continue
        curves = np.array([r[field] for r in runs], float)
        curve = np.median(curves, axis=0) if field == "best_cost_history" else curves.mean(0)
        ax.plot(np.arange(1, len(curve) + 1), curve, color=COLOURS[algorithm],
                label=LABELS[algorithm])
        drawn.append(curve)
    if not drawn:
        plt.close(fig)
        return None
    if field == "best_cost_history":  # early infeasible costs dwarf the end; show the end
        low = min(c.min() for c in drawn)
        top = max(c[len(c) // 10] for c in drawn)
        ax.set_ylim(low - 0.02 * (top - low), top)
    seeds = max(len(groups.get((case, a), [])) for a in SWARMS)
    ax.set(xlabel="iteration", ylabel=ylabel, title=f"{title} in {case} ({seeds} seeds)")
    ax.legend()
    return _save(fig, folder, name)


def _largest(records: list[Record], dims: str) -> str | None:
    names = [(r["number"], r["case"]) for r in records if r["dims"] == dims]
    return max(names)[1] if names else None


def _first_seed(records: list[Record], case: str) -> int:
    return min(r["seed"] for r in records if r["case"] == case)


def _first_seed_runs(records: list[Record], case: str) -> dict[str, Record]:
    """Runs of the case's first seed by algorithm; planners without a solution left out."""
    seed = _first_seed(records, case)
    return {
        r["algorithm"]: r for r in records
        if r["case"] == case and r["seed"] == seed
        and (r["feasible"] or not r["algorithm"].startswith("ompl"))
    }


def _save(fig, folder: Path, name: str) -> str:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(folder / name, dpi=110)
    plt.close(fig)
    return name
