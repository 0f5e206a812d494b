"""Aggregate benchmark records: per (case, algorithm) means, Wilcoxon tests, peer ratios."""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np

Record = dict[str, Any]
REFERENCE = "npso"


@dataclass(frozen=True)
class Cell:
    """Summary of one algorithm on one case over its seeds; metres, seconds."""

    runs: int
    cost_mean: float
    cost_std: float
    cost_median: float
    length_mean: float
    feasible_rate: float
    time_mean: float
    final_diversity: float  # mean over seeds of the last iteration's diversity (eq. 14)
    mean_diversity: float  # mean over seeds of the diversity averaged over iterations


def group(records: list[Record]) -> dict[tuple[str, str], list[Record]]:
    """Records by (case name, algorithm), each list sorted by seed."""
    groups: dict[tuple[str, str], list[Record]] = defaultdict(list)
    for record in records:
        groups[record["case"], record["algorithm"]].append(record)
    return {key: sorted(runs, key=lambda r: r["seed"]) for key, runs in groups.items()}


def summarise(runs: list[Record]) -> Cell:
    """Means (and the cost's sample std) over the runs of one case and algorithm."""
    cost = np.array([r["cost"] for r in runs], float)
    return Cell(
        runs=len(runs),
        cost_mean=_mean(cost),
        cost_std=float(np.nanstd(cost, ddof=1)) if np.sum(~np.isnan(cost)) > 1 else 0.0,
        cost_median=float(np.nanmedian(cost)) if np.any(~np.isnan(cost)) else math.nan,
        length_mean=_mean(np.array([r["length"] for r in runs], float)),
        feasible_rate=float(np.mean([r["feasible"] for r in runs])),
        time_mean=float(np.mean([r["wall_time"] for r in runs])),
        final_diversity=_mean(np.array([r.get("final_diversity", math.nan) for r in runs])),
        mean_diversity=_mean(np.array([r.get("mean_diversity", math.nan) for r in runs])),
    )


def paired_p_value(reference: list[Record], other: list[Record], field: str) -> float:
    """Two-sided Wilcoxon signed-rank p of ``field``, paired by seed; nan if it cannot be tested.

    nan when fewer than two seeds pair up or every difference is zero.
    """
    from scipy.stats import wilcoxon

    theirs = {r["seed"]: r[field] for r in other}
    pairs = np.array([(r[field], theirs[r["seed"]]) for r in reference if r["seed"] in theirs])
    pairs = pairs.reshape(-1, 2).astype(float)
    pairs = pairs[~np.isnan(pairs).any(axis=1)]
    if len(pairs) < 2 or np.all(pairs[:, 0] == pairs[:, 1]):
        return math.nan
    return float(wilcoxon(pairs[:, 0], pairs[:, 1]).pvalue)


def wins(reference: list[Record], other: list[Record], field: str) -> tuple[int, int]:
    """(seeds where the reference is lower, seeds compared) for ``field``, paired by seed."""
    theirs = {r["seed"]: r[field] for r in other}
    pairs = [(r[field], theirs[r["seed"]]) for r in reference if r["seed"] in theirs]
    return sum(a < b for a, b in pairs), len(pairs)


def _mean(values: np.ndarray) -> float:
    values = values[~np.isnan(values)]
    return float(values.mean()) if len(values) else math.nan
