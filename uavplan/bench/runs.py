"""What one benchmark run is (:class:`RunSpec` on a :class:`Case`) and the parts of its
record every planner's runner shares (:mod:`uavplan.bench.runner`, :mod:`uavplan.bench.peers`).

A run's cached record is reused while its fingerprint holds: the case file, the settings,
:data:`BENCH_VERSION` and the source of :data:`RESULT_MODULES`.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

BENCH_VERSION = 2  # bump when a run's meaning changes, to invalidate caches (2: optimum)
RESULT_MODULES = ("world/scenario.py", "planning/spline.py", "planning/cost.py", "planning/pso.py",
                  "planning/planner.py", "planning/swarm.py", "bench/peers.py", "planning/auto.py",
                  "planning/exact.py", "planning/lattice.py", "planning/result.py")
PATH_POINTS = 200  # points of each run's path kept for the figures


@dataclass(frozen=True)
class Case:
    """One scenario file of the benchmark: paper case ``number`` in 2D or 3D."""

    number: int
    dims: str  # "2d" or "3d"
    path: Path

    @property
    def name(self) -> str:
        return f"case{self.number:02d}" + ("-3d" if self.dims == "3d" else "")


@dataclass(frozen=True)
class RunSpec:
    """One run: an algorithm on a case with a seed; ``None`` settings come from the file."""

    case: Case
    algorithm: str
    seed: int
    particles: int | None = None
    iterations: int | None = None
    budget: float | None = None  # s, for time-limited peers (OMPL)

    @property
    def key(self) -> str:
        return f"{self.case.name}-{self.algorithm}-s{self.seed}"

    def fingerprint(self) -> str:
        settings = repr((self.particles, self.iterations, self.budget, BENCH_VERSION))
        text = self.case.path.read_bytes() + settings.encode() + _code_digest()
        return hashlib.sha1(text).hexdigest()


@functools.cache
def _code_digest() -> bytes:
    """Digest of the modules whose code decides a run's outcome."""
    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha1()
    for name in RESULT_MODULES:
        digest.update((package / name).read_bytes())
    return digest.digest()


def thin_path(points: np.ndarray, count: int = PATH_POINTS) -> list[list[float]]:
    """At most ``count`` evenly spaced points of ``points`` (N, 3), first and last kept."""
    index = np.unique(np.linspace(0, len(points) - 1, min(count, len(points))).round().astype(int))
    return np.round(points[index], 3).tolist()


def diversity_summary(history: np.ndarray) -> dict[str, float]:
    """Final-iteration and mean-over-iterations diversity (eq. 14), decision-space metres."""
    return {"final_diversity": float(history[-1]), "mean_diversity": float(history.mean())}
