"""The benchmark's Markdown report: Tables 2-3 analogues, feasibility, time, peers, figures."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .stats import REFERENCE, Record, group, paired_p_value, summarise, wins

LABELS = {
    "cpso": "c-PSO", "wpso": "w-PSO", "npso": "n-PSO",
    "pyswarms-gbest": "pyswarms GlobalBest", "pyswarms-lbest": "pyswarms LocalBest",
    "ompl-rrtstar": "OMPL RRT*", "ompl-bitstar": "OMPL BIT*",
    "auto": "auto (default)", "ompl-bitstar-auto": "OMPL BIT* at auto's time",
}
AUTO = "auto"
BITSTAR_AT_AUTO = "ompl-bitstar-auto"
SWARMS = ("cpso", "wpso", "npso")
SWARM_PEERS = ("pyswarms-gbest", "pyswarms-lbest")
PLANNER_PEERS = ("ompl-rrtstar", "ompl-bitstar")
ALPHA = 0.05


def render(records: list[Record], meta: dict[str, Any], figures: list[str]) -> str:
    """The whole report as Markdown; ``meta`` holds the command, seeds, timing, versions."""
    groups = group(records)
    cases = sorted({(r["dims"], r["number"], r["case"]) for r in records})
    algorithms = {r["algorithm"] for r in records}
    out = [f"# uavplan bench: {meta['title']}", "", *_preamble(meta), ""]
    for dims in ("2d", "3d"):
        names = [name for d, _, name in cases if d == dims]
        if not names:
            continue
        label = "planar, as in the paper" if dims == "2d" else "3D twins"
        out += _cost_table(groups, names, label) + [""]
        out += _median_table(groups, names, label) + [""]
        out += _diversity_table(groups, names, label) + [""]
        out += _feasibility_time_table(groups, names, label, algorithms) + [""]
        if algorithms & set(SWARM_PEERS + PLANNER_PEERS):
            out += _peer_table(groups, names, label, algorithms) + [""]
        if AUTO in algorithms:
            out += _gap_table(groups, names, label, dims) + [""]
    out += _findings(groups, cases, algorithms) + [""]
    if figures:
        out += ["## Figures", ""]
        out += [f"![{name}]({name})" + "\n" for name in figures]
    return "\n".join(out).rstrip() + "\n"


def _preamble(meta: dict[str, Any]) -> list[str]:
    lines = [
        f"Regenerate: `{meta['command']}`",
        "",
        f"- {meta['runs']} runs ({meta['cached']} from cache), seeds {meta['seeds']},"
        f" {meta['jobs']} parallel jobs, {meta['elapsed']:.0f} s wall time for this invocation"
        f" (sum of run times {meta['run_time']:.0f} s).",
        f"- Machine: {meta['machine']}. Versions: {meta['versions']}.",
        "- Cost F = path length + NFZ penalty (uavplan.planning.cost), metres, best over the run,"
        " on the swarm's M samples. Wall time per run includes building the cost and the"
        " final smoothing.",
        "- Diversity is eq. 14 in decision space (handle coordinates, metres):"
        " *final* = last iteration, *mean* = averaged over all iterations; each then averaged"
        " over seeds.",
        f"- p-values: two-sided Wilcoxon signed-rank test, n-PSO vs the other, paired by seed;"
        f" **bold** marks the best mean in a row; `*` p < {ALPHA}; `n/a` when it cannot be"
        " tested (fewer than 2 seeds or no differences).",
    ]
    for name, reason in meta.get("missing", {}).items():
        lines.append(f"- **{LABELS.get(name, name)} not run**: {reason}.")
    return lines


def _cost_table(groups, names, label) -> list[str]:
    head = [
        f"## Table 2 analogue: best cost, mean ± std ({label})", "",
        "| case | side m | NFZ | particles × iterations | c-PSO | w-PSO | n-PSO |"
        " p n vs c | p n vs w | n-PSO lower (vs c, vs w) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    rows = []
    for name in names:
        present = [a for a in SWARMS if (name, a) in groups]
        if not present:
            continue
        first = groups[name, present[0]][0]
        cells = {a: summarise(groups[name, a]) for a in present}
        best = min(present, key=lambda a: cells[a].cost_mean)
        shown = [_bold(f"{cells[a].cost_mean:.3f} ± {cells[a].cost_std:.3f}", a == best)
                 if a in cells else "—" for a in SWARMS]
        tests, counts = [], []
        for other in ("cpso", "wpso"):
            if (name, REFERENCE) in groups and (name, other) in groups:
                ref, them = groups[name, REFERENCE], groups[name, other]
                tests.append(_p(paired_p_value(ref, them, "cost")))
                lower, total = wins(ref, them, "cost")
                counts.append(f"{lower}/{total}")
            else:
                tests.append("—")
                counts.append("—")
        rows.append(
            f"| {name} | {first['size']:g} | {first['nfz']} |"
            f" {first['particles']} × {first['iterations']} | " + " | ".join(shown)
            + f" | {tests[0]} | {tests[1]} | {', '.join(counts)} |"
        )
    return head + rows


def _median_table(groups, names, label) -> list[str]:
    head = [
        f"Median best cost ({label}): the typical run, insensitive to the few runs that end"
        " infeasible with a large penalty.", "",
        "| case | c-PSO | w-PSO | n-PSO |", "|---|---|---|---|",
    ]
    rows = []
    for name in names:
        cells = {a: summarise(groups[name, a]).cost_median for a in SWARMS if (name, a) in groups}
        if not cells:
            continue
        best = min(cells, key=cells.get)
        shown = [_bold(f"{cells[a]:.3f}", a == best) if a in cells else "—" for a in SWARMS]
        rows.append(f"| {name} | " + " | ".join(shown) + " |")
    return head + rows


def _diversity_table(groups, names, label) -> list[str]:
    head = [
        f"## Table 3 analogue: diversity, eq. 14 ({label})", "",
        "| case | c-PSO final | w-PSO final | n-PSO final | c-PSO mean | w-PSO mean | n-PSO mean |"
        " p mean n vs c | p mean n vs w |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rows = []
    for name in names:
        cells = {a: summarise(groups[name, a]) for a in SWARMS if (name, a) in groups}
        if not cells:
            continue
        final_best = max(cells, key=lambda a: cells[a].final_diversity)
        mean_best = max(cells, key=lambda a: cells[a].mean_diversity)
        finals = [_bold(f"{cells[a].final_diversity:.3f}", a == final_best) if a in cells
                  else "—" for a in SWARMS]
        means = [_bold(f"{cells[a].mean_diversity:.3f}", a == mean_best) if a in cells
                 else "—" for a in SWARMS]
        tests = [
            _p(paired_p_value(groups[name, REFERENCE], groups[name, o], "mean_diversity"))
            if (name, REFERENCE) in groups and (name, o) in groups else "—"
            for o in ("cpso", "wpso")
        ]
        rows.append(f"| {name} | " + " | ".join(finals + means + tests) + " |")
    return head + rows + ["", "Bold: the most diverse swarm of the row."]


def _feasibility_time_table(groups, names, label, algorithms) -> list[str]:
    shown = [a for a in (*SWARMS, AUTO, *SWARM_PEERS, *PLANNER_PEERS, BITSTAR_AT_AUTO)
             if a in algorithms]
    head = [
        f"## Feasibility rate and mean wall time per run (Fig. 4 analogue; {label})", "",
        "| case | " + " | ".join(f"{LABELS[a]} feasible" for a in shown) + " | "
        + " | ".join(f"{LABELS[a]} s" for a in SWARMS if a in algorithms)
        + " | n-PSO / w-PSO time |",
        "|---|" + "---|" * (len(shown) + sum(a in algorithms for a in SWARMS) + 1),
    ]
    rows = []
    for name in names:
        rates = [f"{summarise(groups[name, a]).feasible_rate:.0%}" if (name, a) in groups
                 else "—" for a in shown]
        times = {a: summarise(groups[name, a]).time_mean for a in SWARMS if (name, a) in groups}
        ratio = (f"{times['npso'] / times['wpso']:.2f}" if {"npso", "wpso"} <= set(times)
                 else "—")
        rows.append(
            f"| {name} | " + " | ".join(rates) + " | "
            + " | ".join(f"{times[a]:.3f}" for a in SWARMS if a in times) + f" | {ratio} |"
        )
    return head + rows + [
        "", "Feasible: the final path clears every NFZ by the scenario's clearance and stays"
        " in the bounds (our swarms: the smoothed output path; pyswarms: the interpolating"
        " spline through its best handles; OMPL: an exact solution).",
    ]


def _peer_table(groups, names, label, algorithms) -> list[str]:
    swarm_peers = [a for a in SWARM_PEERS if a in algorithms]
    planners = [a for a in PLANNER_PEERS if a in algorithms]
    head = [
        f"## Peers as ratios to n-PSO ({label})", "",
        "Swarm peers: mean best cost / n-PSO's (same cost function; < 1 means cheaper"
        " than n-PSO). Planners: mean path length / n-PSO's mean path length (polyline"
        " lengths; OMPL returns polylines, n-PSO a smoothed spline), feasible runs only,"
        " with the same wall time as n-PSO. Straight line: the lower bound on any length.",
        "",
        "| case | " + " | ".join(f"{LABELS[a]} cost ratio" for a in swarm_peers)
        + (" | " if swarm_peers and planners else "")
        + " | ".join(f"{LABELS[a]} length ratio" for a in planners)
        + " | straight / n-PSO length |",
        "|---|" + "---|" * (len(swarm_peers) + len(planners) + 1),
    ]
    rows, ratios = [], {a: [] for a in swarm_peers + planners}
    for name in names:
        if (name, REFERENCE) not in groups:
            continue
        ref = summarise(groups[name, REFERENCE])
        ref_feasible = [r for r in groups[name, REFERENCE] if r["feasible"]]
        ref_length = float(np.mean([r["length"] for r in ref_feasible])) if ref_feasible \
            else math.nan
        cells = []
        for a in swarm_peers:
            value = summarise(groups[name, a]).cost_mean / ref.cost_mean \
                if (name, a) in groups else math.nan
            ratios[a].append(value)
            cells.append(_ratio(value))
        for a in planners:
            runs = [r for r in groups.get((name, a), []) if r["feasible"]]
            value = float(np.mean([r["length"] for r in runs])) / ref_length if runs \
                else math.nan
            ratios[a].append(value)
            cells.append(_ratio(value) + ("" if runs else " (none feasible)"))
        straight = groups[name, REFERENCE][0]["straight"] / ref_length
        rows.append(f"| {name} | " + " | ".join(cells) + f" | {_ratio(straight)} |")
    summary = ["| geometric mean | " + " | ".join(_ratio(_geomean(ratios[a])) for a in ratios)
               + " | |"]
    return head + rows + summary


def _gap_table(groups, names, label, dims) -> list[str]:
    """The default pipeline's optimality gap: median length over the exact planar optimum
    (uavplan.planning.exact, zones + clearance) and over OMPL BIT* given auto's wall time."""
    head = [
        f"## Default pipeline (auto): optimality gap ({label})", "",
        "Median path length over feasible runs. *optimum*: the exact shortest path of the"
        " planar case (tangent visibility graph over the discs the zones + clearance cut"
        " from the plane, inside the bounds); the planner must keep 2 cm more. *BIT* at"
        " auto's time*: OMPL BIT* given the wall time auto took on that seed; *BIT* at"
        " n-PSO's time*: the peer row above.", "",
        "| case | optimum m | auto m | auto / optimum | n-PSO / optimum | auto feasible |"
        " auto mean s | BIT* at auto's time m (solved) | auto / BIT* (auto's time) |"
        " auto / BIT* (n-PSO's time) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def median(name, algorithm):
        runs = [r["length"] for r in groups.get((name, algorithm), []) if r["feasible"]]
        return (float(np.median(runs)) if runs else math.nan), len(runs)

    rows, gaps = [], []
    for name in names:
        if (name, AUTO) not in groups:
            continue
        runs = groups[name, AUTO]
        optimum = float(runs[0].get("optimum", math.nan))
        auto, _ = median(name, AUTO)
        npso, _ = median(name, "npso")
        bit, solved = median(name, BITSTAR_AT_AUTO)
        bit_npso, _ = median(name, "ompl-bitstar")
        gaps.append(auto / optimum)
        tried = len(groups.get((name, BITSTAR_AT_AUTO), []))
        rows.append(
            f"| {name} | {_num(optimum)} | {_num(auto)} | {_ratio(auto / optimum)} |"
            f" {_ratio(npso / optimum)} | {summarise(runs).feasible_rate:.0%} |"
            f" {summarise(runs).time_mean:.3f} | {_num(bit)} ({solved}/{tried}) |"
            f" {_ratio(auto / bit)} | {_ratio(auto / bit_npso)} |")
    worst = [g for g in gaps if not math.isnan(g)]
    tail = ["", f"Largest auto / optimum over these cases: {max(worst):.4f}."] if worst else []
    return head + rows + tail


def _num(value: float) -> str:
    return "—" if math.isnan(value) else f"{value:.3f}"


def _findings(groups, cases, algorithms) -> list[str]:
    lines = ["## Findings (computed from the tables above)", ""]
    for dims in ("2d", "3d"):
        names = [n for d, _, n in cases if d == dims
                 and all((n, a) in groups for a in SWARMS)]
        if not names:
            continue
        label = "planar" if dims == "2d" else "3D"
        best = {a: 0 for a in SWARMS}
        significant = {"cpso": 0, "wpso": 0}
        worse = {"cpso": 0, "wpso": 0}
        more_diverse = 0
        for name in names:
            cells = {a: summarise(groups[name, a]) for a in SWARMS}
            best[min(SWARMS, key=lambda a: cells[a].cost_mean)] += 1
            for other in significant:
                p = paired_p_value(groups[name, REFERENCE], groups[name, other], "cost")
                if p < ALPHA:
                    lower = cells[REFERENCE].cost_mean < cells[other].cost_mean
                    significant[other] += lower
                    worse[other] += not lower
            more_diverse += cells["npso"].mean_diversity > max(
                cells["cpso"].mean_diversity, cells["wpso"].mean_diversity)
        n = len(names)
        lines += [
            f"- {label}: lowest mean cost in {best['npso']}/{n} cases for n-PSO,"
            f" {best['wpso']}/{n} for w-PSO, {best['cpso']}/{n} for c-PSO.",
            f"- {label}: n-PSO significantly cheaper (p < {ALPHA}) than c-PSO in"
            f" {significant['cpso']}/{n} cases and than w-PSO in {significant['wpso']}/{n};"
            f" significantly dearer than c-PSO in {worse['cpso']}/{n}, than w-PSO in"
            f" {worse['wpso']}/{n}.",
            f"- {label}: n-PSO has the highest mean-over-iterations diversity in"
            f" {more_diverse}/{n} cases.",
        ]
        times = [summarise(groups[name, "npso"]).time_mean
                 / summarise(groups[name, "wpso"]).time_mean for name in names]
        lines.append(f"- {label}: n-PSO takes {_geomean(times):.2f}× w-PSO's wall time"
                     f" (geometric mean over cases; range {min(times):.2f}–{max(times):.2f}).")
    return lines


def _bold(text: str, on: bool) -> str:
    return f"**{text}**" if on else text


def _p(p: float) -> str:
    if math.isnan(p):
        return "n/a"
    return f"{p:.2g}" + ("*" if p < ALPHA else "")


def _ratio(value: float) -> str:
    return "—" if math.isnan(value) else f"{value:.3f}"


def _geomean(values: list[float]) -> float:
    values = [v for v in values if not math.isnan(v) and v > 0]
    return float(np.exp(np.mean(np.log(values)))) if values else math.nan
