"""The planner end to end: endpoints, determinism, feasibility, detours."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scene, walled_scene

from uavplan import parse_scenario, plan
from uavplan.cost import segment_squared_distances
from uavplan.scenario import ALGORITHMS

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


def test_handles_and_samples_can_be_overridden():
    result = plan(parse_scenario(EASY), handles=3, samples=40)
    assert (result.handle_count, result.sample_count) == (3, 40)
    assert result.handles.shape == (3, 3)


def test_walled_off_goal_is_reported_infeasible():
    s = parse_scenario(walled_scene())
    result = plan(s, particles=20, iterations=20)
    assert not result.feasible
    assert result.min_clearance < s.clearance
