"""The planner end to end: endpoints, determinism, feasibility, detours."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scene, walled_scene
from scenes import random_scene

from uavplan import parse_scenario
from uavplan.core.errors import InputError
from uavplan.planning import planner, swarm
from uavplan.planning.cost import segment_squared_distances
from uavplan.planning.flyable import ROUNDING_MARGIN
from uavplan.planning.pso import SwarmResult
from uavplan.planning.swarm import DEFAULT_HANDLES, OUTPUT_SPACING, PLANNING_MARGIN, default_samples
from uavplan.world.scenario import PSO_ALGORITHMS as ALGORITHMS  # the paper's variants

EASY = scene(
    nfz=[{"center": [30, 70, 20], "radius": 10}, {"center": [70, 30, 20], "radius": 10}],
)
# One big zone on the straight start-goal line.
BLOCKED = scene(
    start=[10, 50, 20], goal=[90, 50, 20],
    nfz=[{"center": [50, 50, 20], "radius": 20}],
    clearance=2.0,
)
PLANAR = scene(
    bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
    start=[5, 50, 15], goal=[95, 50, 15],
    nfz=[{"center": [50, 52, 15], "radius": 15}, {"center": [20, 20, 40], "radius": 5}],
)


def plan(scenario, **settings):
    """The paper's swarm (n-PSO unless told): these tests are of the swarm planner; the
    default pipeline (auto) has tests/test_auto.py."""
    settings.setdefault("algorithm", "npso")
    return planner.plan(scenario, **settings)


def _clearances(result):
    s = result.scenario
    a, b = result.path[:-1], result.path[1:]
    d = np.sqrt(segment_squared_distances(a, b, s.nfz_centers)) - s.nfz_radii
    return d.min()


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_endpoints_are_start_and_goal(algorithm):
    result = plan(parse_scenario(EASY), algorithm=algorithm)
    assert np.array_equal(result.path[0], result.scenario.start)
    assert np.array_equal(result.path[-1], result.scenario.goal)


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_same_seed_same_result(algorithm):
    s = parse_scenario(BLOCKED)
    a = plan(s, algorithm=algorithm, seed=7)
    b = plan(s, algorithm=algorithm, seed=7)
    c = plan(s, algorithm=algorithm, seed=8)
    assert np.array_equal(a.path, b.path)
    assert np.array_equal(a.best_cost_history, b.best_cost_history)
    assert np.array_equal(a.diversity_history, b.diversity_history)
    assert not np.array_equal(a.path, c.path)


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_every_variant_finds_a_feasible_path_on_an_easy_scene(algorithm):
    result = plan(parse_scenario(EASY), algorithm=algorithm)
    assert result.feasible
    assert result.min_clearance >= result.scenario.clearance
    straight = np.linalg.norm(result.scenario.goal - result.scenario.start)
    assert straight <= result.length < 1.05 * straight


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_blocked_straight_line_is_flown_around(algorithm):
    s = parse_scenario(BLOCKED)
    straight = segment_squared_distances(s.start[None], s.goal[None], s.nfz_centers)
    assert np.sqrt(straight[0, 0]) < s.nfz_radii[0]  # the straight line is blocked
    result = plan(s, algorithm=algorithm, particles=40, iterations=60)
    assert result.feasible
    assert _clearances(result) >= s.clearance - 1e-6  # between samples too
    assert result.length > np.linalg.norm(s.goal - s.start) + 5.0
    # It goes around: some sample is at least radius + clearance off the line.
    assert np.linalg.norm(result.path[:, 1:] - s.start[1:], axis=1).max() >= 22.0


def test_planar_scenario_stays_at_its_altitude():
    result = plan(parse_scenario(PLANAR))
    assert result.feasible
    assert np.all(result.path[:, 2] == 15.0)
    assert np.all(result.handles[:, 2] == 15.0)


def test_result_records_histories_and_settings():
    result = plan(parse_scenario(EASY), algorithm="npso", particles=12, iterations=9, seed=3)
    assert (result.particles, result.iterations, result.seed) == (12, 9, 3)
    assert len(result.best_cost_history) == len(result.diversity_history) == 9
    assert result.best_cost_history[-1] == pytest.approx(result.cost)
    assert result.handles.shape == (result.handle_count, 3)
    assert result.wall_time > 0


def test_handles_and_samples_can_be_overridden(monkeypatch):
    s = parse_scenario(EASY)
    assert DEFAULT_HANDLES != 5 and default_samples(s) != 40
    built = []
    real = swarm.build_problem
    monkeypatch.setattr(swarm, "build_problem", lambda *a: built.append(a[1:]) or real(*a))
    result = plan(s, handles=5, samples=40)
    assert built == [(5, 40)]  # the swarm searched 5 handles on 40 samples
    assert (result.handle_count, result.sample_count) == (5, 40)
    assert result.handles.shape == (5, 3)
    default = plan(s)
    assert default.handles.shape == (DEFAULT_HANDLES, 3) and built[-1] == (DEFAULT_HANDLES,
                                                                          default_samples(s))


def test_walled_off_goal_is_reported_infeasible():
    s = parse_scenario(walled_scene())
    result = plan(s, particles=20, iterations=20)
    assert not result.feasible
    assert result.min_clearance < s.clearance


def _fixed_swarm(position):
    """A stand-in for the optimiser that returns ``position`` as the best handles."""

    def optimise(problem, lower, upper, variant, particles, iterations, rng, progress=None):
        x = np.asarray(position, float)[None]
        cost = float(problem(x)[0])
        return SwarmResult(x[0], cost, np.full(iterations, cost), np.zeros(iterations),
                           np.ones(iterations, dtype=int))

    return optimise


def test_a_polyline_through_a_zone_between_its_samples_is_not_feasible(monkeypatch):
    # Straight path, a 5 cm zone centred on it halfway between two 0.5 m samples: every
    # sample clears it by 0.2 m (> the 0.1 m clearance) but the polyline crosses it.
    start, goal = np.array([5.0, 50.0, 20.0]), np.array([95.0, 50.0, 20.0])
    s = parse_scenario(scene(start=start.tolist(), goal=goal.tolist(), clearance=0.1,
                             nfz=[{"center": [50.25, 50.0, 20.0], "radius": 0.05}]))
    handles = [start + (goal - start) * k / 4 for k in (1, 2, 3)]
    monkeypatch.setattr(swarm, "optimise", _fixed_swarm(np.ravel(handles)))
    result = plan(s, samples=50)
    assert not result.feasible
    assert result.min_clearance == pytest.approx(-0.05, abs=1e-6)  # exact, between samples


@pytest.mark.parametrize("seed", range(6))
def test_feasible_means_the_polyline_clears_by_the_export_margin(seed):
    data = random_scene(seed, n_nfz=30, clearance=1.0)
    s = parse_scenario(data)
    result = plan(s, particles=30, iterations=40)
    assert result.feasible
    assert _clearances(result) >= s.clearance + ROUNDING_MARGIN
    assert result.min_clearance == pytest.approx(_clearances(result), abs=1e-9)
    gaps = np.linalg.norm(np.diff(result.path, axis=0), axis=1)
    # evenly spaced along the path: about every 0.5 m (they were 1.3-2.1 m apart)
    assert gaps.max() <= OUTPUT_SPACING * 1.01
    if result.curve != "polyline":
        assert gaps.min() >= OUTPUT_SPACING * 0.9


def test_a_zone_the_cost_inflates_into_the_plane_is_not_pruned():
    # Planar at z = 15 with clearance 1; the zone's surface is 1.01 m below the plane,
    # right under the straight line: clear by clearance + 0.1 m only around its top.
    s = parse_scenario(scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
                             start=[5, 50, 15], goal=[95, 50, 15], clearance=1.0,
                             nfz=[{"center": [50, 50, 15 - 5 - 1.01], "radius": 5}]))
    centers, radii = swarm._relevant_zones(s)
    assert len(centers) == 1 and radii[0] == pytest.approx(5 + 1 + PLANNING_MARGIN)
    result = plan(s)
    assert result.feasible and _clearances(result) >= 1.0 + ROUNDING_MARGIN


def test_work_no_grid_can_bin_is_refused_at_once(monkeypatch):
    """3,000 zones of 150 m over a 100 m scene: no cell lists fewer than all of them, so
    2,000 particles x 2,000 iterations would test 3e11 segment-zone pairs."""
    rng = np.random.default_rng(0)
    centers = np.column_stack([rng.uniform(0, 100, (3000, 2)), rng.uniform(165, 195, 3000)])
    s = parse_scenario(scene(start=[5, 5, 5], goal=[95, 90, 5],
                             nfz=[{"center": c.tolist(), "radius": 150.0} for c in centers]))
    monkeypatch.setattr(swarm, "optimise", _fixed_swarm([50.0] * 9))
    with pytest.raises(InputError, match=r"3000 NFZ are too large or too close together to"
                                         r" sort into cells: .* more than the 6e\+09") as caught:
        plan(s, particles=2000, iterations=2000)
    assert caught.value.exit_code == 2
    assert plan(s, particles=20, iterations=10).handles.shape == (3, 3)  # small work: planned
