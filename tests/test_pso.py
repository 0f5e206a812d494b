"""The swarm: update rules, n-PSO's neighbourhood (eqs. 12-13), diversity (eqs. 14-15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavplan.planning.pso import (
    VARIANTS,
    ConstrictionVelocity,
    DynamicNeighbourhood,
    GlobalBest,
    InertiaVelocity,
    Variant,
    diversity,
    optimise,
)


def sphere(x: np.ndarray) -> np.ndarray:
    return ((x - 0.3) ** 2).sum(axis=1)


def test_diversity_hand_examples():
    square = np.array([[0, 0], [2, 0], [0, 2], [2, 2]], float)
    assert diversity(square) == pytest.approx(math.sqrt(2))
    assert diversity(np.array([[0, 0, 0], [4, 0, 0]], float)) == pytest.approx(2.0)
    assert diversity(np.ones((5, 3))) == 0.0


def test_constriction_velocity_formula():
    rule = ConstrictionVelocity()
    v = rule(np.array([1.0]), np.array([2.0]), np.array([3.0]), 0.5, 0.25, 0, 10)
    assert v == pytest.approx([0.729 * (1 + 2.05 * 0.5 * 2 + 2.05 * 0.25 * 3)])


def test_inertia_falls_linearly_from_0_6_to_0_2():
    rule = InertiaVelocity()
    # 101 iterations t = 0 .. 100: steps of 0.004, 0.2 exactly at the last one
    assert [rule.inertia(t, 101) for t in (0, 1, 50, 100)] == pytest.approx([0.6, 0.596, 0.4, 0.2])
    assert rule.inertia(1, 1) == rule.inertia(0, 1) == 0.6
    v = rule(np.array([1.0]), np.array([2.0]), np.array([3.0]), 0.5, 0.25, 50, 101)
    assert v == pytest.approx([0.4 * 1 + 2.0 * 0.5 * 2 + 1.5 * 0.25 * 3])


def test_the_loop_uses_inertia_0_6_first_and_0_2_last():
    """The weights the loop really applies, read back from its velocity updates."""
    used = []

    class Recording(InertiaVelocity):
        def __call__(self, v, to_personal, to_social, r1, r2, t, total):
            used.append(self.inertia(t, total))
            return super().__call__(v, to_personal, to_social, r1, r2, t, total)

    variant = Variant("wpso", Recording(), GlobalBest())
    optimise(sphere, np.zeros(2), np.ones(2), variant, 5, 6, np.random.default_rng(0))
    assert used == pytest.approx([0.6, 0.52, 0.44, 0.36, 0.28, 0.2])


def test_paper_parameters():
    assert VARIANTS["cpso"].velocity == ConstrictionVelocity(k=0.729, c1=2.05, c2=2.05)
    assert VARIANTS["wpso"].velocity == InertiaVelocity(0.6, 0.2, 2.0, 1.5)
    assert VARIANTS["npso"].velocity == VARIANTS["wpso"].velocity
    assert isinstance(VARIANTS["wpso"].social, GlobalBest)
    assert isinstance(VARIANTS["npso"].social, DynamicNeighbourhood)


def test_neighbourhood_follows_best_personal_best_among_nearest():
    # Current positions pair particles {0, 1} and {2, 3}; personal bests pair {0, 2}
    # and {1, 3}: a rule measuring nearness between personal bests gives other targets.
    x = np.array([[0.0], [1.0], [10.0], [11.0]])
    pbest = np.array([[0.5], [10.5], [1.5], [11.5]])
    cost = np.array([5.0, 1.0, 3.0, 4.0])
    rule = DynamicNeighbourhood()
    # t = 1 of 4 with 4 particles: nhsize = 1 + 1 * 4/4 = 2.
    targets, k = rule(x, pbest, cost, 1, 4)
    assert k == 2
    assert targets[:, 0] == pytest.approx([10.5, 10.5, 1.5, 1.5])  # by current position
    # (by personal best it would be [1.5, 10.5, 1.5, 10.5])
    # t = 0: nhsize = 1, every particle follows its own personal best.
    targets, k = rule(x, pbest, cost, 0, 4)
    assert k == 1
    assert targets == pytest.approx(pbest)


def test_neighbourhood_includes_the_particle_itself():
    x = np.array([[0.0], [3.0], [4.0]])
    pbest = np.array([[7.0], [8.0], [9.0]])
    cost = np.array([1.0, 2.0, 3.0])
    # k = 2: particle 0's nearest are itself and particle 1; particle 2's itself and 1
    targets, k = DynamicNeighbourhood()(x, pbest, cost, 1, 3)  # 1 + 1 * 3/3 = 2
    assert k == 2
    assert targets[:, 0] == pytest.approx([7.0, 8.0, 8.0])


@pytest.mark.parametrize(("particles", "iterations", "expected"), [
    # eq. 12 by hand: nhsize(t) = 1 + t * N_pop / MaxIt, the particles followed ceil(nhsize)
    (6, 4, [1, 3, 4, 6]),  # 1, 2.5, 4, 5.5
    (10, 4, [1, 4, 6, 9]),  # 1, 3.5, 6, 8.5: N_pop > 2 MaxIt, never the whole swarm
    (5, 3, [1, 3, 5]),  # 1, 2.67, 4.33
    (4, 8, [1, 2, 2, 3, 3, 4, 4, 4]),  # 1, 1.5, 2, 2.5, 3, 3.5, 4 (capped), 4
])
def test_neighbourhood_size_follows_eq_12(particles, iterations, expected):
    result = optimise(
        sphere, np.zeros(4), np.ones(4), VARIANTS["npso"], particles, iterations,
        np.random.default_rng(0),
    )
    assert result.neighbourhood_history.tolist() == expected


def test_paper_cases_reach_the_whole_swarm_by_the_last_iteration():
    for particles, iterations in [(100, 100), (200, 150)]:
        sizes = optimise(sphere, np.zeros(2), np.ones(2), VARIANTS["npso"], particles,
                         iterations, np.random.default_rng(0)).neighbourhood_history
        assert sizes[0] == 1 and sizes[-1] == particles and np.all(np.diff(sizes) >= 0)
    assert DynamicNeighbourhood().size(1, 100, 100) == 2  # 1 + 1 * 100/100
    assert DynamicNeighbourhood().size(1, 150, 200) == 3  # ceil(2.33)


def test_global_variants_follow_the_whole_swarm():
    for name in ("cpso", "wpso"):
        result = optimise(sphere, np.zeros(3), np.ones(3), VARIANTS[name], 20, 10,
                          np.random.default_rng(0))
        assert set(result.neighbourhood_history.tolist()) == {20}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_each_variant_minimises_and_records_history(name):
    result = optimise(sphere, np.zeros(3), np.ones(3), VARIANTS[name], 40, 60,
                      np.random.default_rng(1))
    assert result.best_cost < 1e-3
    assert result.best_position == pytest.approx(np.full(3, 0.3), abs=0.05)
    assert len(result.best_cost_history) == len(result.diversity_history) == 60
    assert np.all(np.diff(result.best_cost_history) <= 0)  # best cost never worsens
    assert result.best_cost_history[-1] == result.best_cost
    assert result.diversity_history[-1] < result.diversity_history[0]


def test_positions_stay_in_the_box():
    seen = []

    def cost(x):
        seen.append(x.copy())
        return -x.sum(axis=1)  # pushes every particle into the upper corner

    optimise(cost, np.zeros(2), np.ones(2), VARIANTS["cpso"], 10, 20, np.random.default_rng(2))
    allx = np.concatenate(seen)
    assert allx.min() >= 0.0 and allx.max() <= 1.0
