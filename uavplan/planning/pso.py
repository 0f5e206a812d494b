"""Particle swarm optimisation: one loop, three variants (paper Sect. 4).

A variant is a :class:`Variant`: a velocity rule (eq. 8 with inertia or
constriction) and a social-best rule (global best, eq. 11, or the best personal
best of a dynamic neighbourhood, eqs. 12-13). Everything is evaluated as arrays
over the whole swarm.

Velocity clamping and bounds: each velocity component is clamped to
``VELOCITY_FRACTION`` of that variable's range. A particle leaving the box is put
back on the violated face and that velocity component is reversed (reflection),
so it does not stick to the wall.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

VELOCITY_FRACTION = 0.2

CostFunction = Callable[[np.ndarray], np.ndarray]  # (P, D) positions -> (P,) costs
Progress = Callable[[int, int], None]  # (iterations done, total)


@dataclass(frozen=True)
class ConstrictionVelocity:
    """Clerc's constriction (c-PSO): v = k (v + c1 r1 (p - x) + c2 r2 (s - x))."""

    k: float = 0.729
    c1: float = 2.05
    c2: float = 2.05

    def __call__(self, v, to_personal, to_social, r1, r2, t: int, total: int) -> np.ndarray:
        return self.k * (v + self.c1 * r1 * to_personal + self.c2 * r2 * to_social)


@dataclass(frozen=True)
class InertiaVelocity:
    """Linearly falling inertia (eqs. 8-9): v = w(t) v + c1 r1 (p - x) + c2 r2 (s - x)."""

    w_start: float = 0.6
    w_end: float = 0.2
    c1: float = 2.0
    c2: float = 1.5

    def inertia(self, t: int, total: int) -> float:
        """w(t) for iteration t = 0 .. total - 1 (eq. 9): w_start at the first iteration,
        w_end exactly at the last (the paper's 0.6 -> 0.2); w_start when total is 1."""
        if total <= 1:
            return self.w_start
        return self.w_start - t * (self.w_start - self.w_end) / (total - 1)

    def __call__(self, v, to_personal, to_social, r1, r2, t: int, total: int) -> np.ndarray:
        w = self.inertia(t, total)
        return w * v + self.c1 * r1 * to_personal + self.c2 * r2 * to_social


@dataclass(frozen=True)
class GlobalBest:
    """Every particle follows the swarm's best personal best (eq. 11)."""

    def size(self, t: int, total: int, particles: int) -> int:
        return particles

    def __call__(self, x, pbest, pbest_cost, t: int, total: int) -> tuple[np.ndarray, int]:
        return pbest[np.argmin(pbest_cost)][None, :], len(x)


@dataclass(frozen=True)
class DynamicNeighbourhood:
    """n-PSO: follow the best personal best among the ⌈nhsize⌉ nearest particles.

    nhsize = 1 at t = 0 and grows by N_pop / MaxIt per iteration (eq. 12), capped
    at the swarm. Nearness is Euclidean distance between current positions in
    decision space; a particle is its own nearest neighbour.
    """

    def size(self, t: int, total: int, particles: int) -> int:
        """⌈nhsize⌉ at iteration t (eq. 12), between 1 and ``particles``."""
        nhsize = 1.0 + t * particles / total
        return min(particles, math.ceil(nhsize - 1e-9))

    def __call__(self, x, pbest, pbest_cost, t: int, total: int) -> tuple[np.ndarray, int]:
        n = len(x)
        k = self.size(t, total, n)
        if k >= n:
            return pbest[np.argmin(pbest_cost)][None, :], n
        if k == 1:
            return pbest, 1
        # Columns in order of rising personal-best cost: a particle's neighbourhood
        # best is its first column within its k-th smallest distance.
        order = np.argsort(pbest_cost, kind="stable")
        y = x[order]
        d2 = (y**2).sum(axis=1)[None, :] - 2.0 * x @ y.T  # + |x_i|^2 does not change ranks
        d2[order, np.arange(n)] = -np.inf  # self first, whatever the rounding
        kth = np.partition(d2, k - 1, axis=1)[:, k - 1 : k]
        best = order[np.argmax(d2 <= kth, axis=1)]
        return pbest[best], k


@dataclass(frozen=True)
class Variant:
    """A PSO variant: how velocity is updated and whom a particle follows."""

    name: str
    velocity: ConstrictionVelocity | InertiaVelocity
    social: GlobalBest | DynamicNeighbourhood


VARIANTS: dict[str, Variant] = {
    "cpso": Variant("cpso", ConstrictionVelocity(), GlobalBest()),
    "wpso": Variant("wpso", InertiaVelocity(), GlobalBest()),
    "npso": Variant("npso", InertiaVelocity(), DynamicNeighbourhood()),
}


@dataclass
class SwarmResult:
    """Outcome of one optimisation; histories have one entry per iteration."""

    best_position: np.ndarray  # (D,)
    best_cost: float
    best_cost_history: np.ndarray = field(repr=False)  # (T,)
    diversity_history: np.ndarray = field(repr=False)  # (T,) eq. 14
    neighbourhood_history: np.ndarray = field(repr=False)  # (T,) particles followed


def diversity(x: np.ndarray) -> float:
    """Mean distance of particles (P, D) to the swarm centroid (eqs. 14-15)."""
    return float(np.sqrt(((x - x.mean(axis=0)) ** 2).sum(axis=1)).mean())


def optimise(
    cost: CostFunction,
    lower: np.ndarray,
    upper: np.ndarray,
    variant: Variant,
    particles: int,
    iterations: int,
    rng: np.random.Generator,
    progress: Progress | None = None,
) -> SwarmResult:
    """Minimise ``cost`` over the box [lower, upper] (D,) with ``variant``.

    Positions start uniform in the box, velocities at zero. The same ``rng``
    state gives the same result.
    """
    dim = lower.shape[0]
    vmax = VELOCITY_FRACTION * (upper - lower)
    x = rng.uniform(lower, upper, size=(particles, dim))
    v = np.zeros_like(x)
    pbest, pbest_cost = x.copy(), cost(x)
    best_hist = np.empty(iterations)
    div_hist = np.empty(iterations)
    nh_hist = np.empty(iterations, dtype=int)
    for t in range(iterations):
        social, nh_hist[t] = variant.social(x, pbest, pbest_cost, t, iterations)
        r1 = rng.random((particles, dim))
        r2 = rng.random((particles, dim))
        v = variant.velocity(v, pbest - x, social - x, r1, r2, t, iterations)
        np.clip(v, -vmax, vmax, out=v)
        x = x + v
        outside = (x < lower) | (x > upper)
        v[outside] = -v[outside]
        np.clip(x, lower, upper, out=x)
        c = cost(x)
        better = c < pbest_cost
        pbest[better] = x[better]
        pbest_cost[better] = c[better]
        best_hist[t] = pbest_cost.min()
        div_hist[t] = diversity(x)
        if progress is not None:
            progress(t + 1, iterations)
    i = int(np.argmin(pbest_cost))
    return SwarmResult(pbest[i].copy(), float(pbest_cost[i]), best_hist, div_hist, nh_hist)
