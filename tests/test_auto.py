"""The default pipeline (``auto``): exact route in the plane, plane routes in 3D, n-PSO
restarts as the fallback, and "no path exists" said when it is known."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import scene, walled_scene

import uavplan.planning.auto as auto
from uavplan.cli import main
from uavplan.mission.export import export_mission
from uavplan.mission.settings import ExportSettings
from uavplan.planning.cruise import CruiseRoute
from uavplan.planning.exact import planar_optimum
from uavplan.planning.flyable import required_clearance
from uavplan.planning.planner import plan
from uavplan.world.scenario import parse_scenario
from uavplan.world.spheres import spheres_clearance as polyline_clearance

NO_ROUTE = CruiseRoute(None, float("inf"), None, False, 0)
PLANAR = scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]}, start=[5, 5, 15],
               goal=[95, 90, 15],
               nfz=[{"center": [50, 50, 15], "radius": 12}, {"center": [25, 30, 12], "radius": 8},
                    {"center": [75, 70, 18], "radius": 9}])


def test_planar_default_is_within_a_fraction_of_a_percent_of_the_exact_optimum():
    s = parse_scenario(PLANAR)
    result = plan(s)
    assert result.algorithm == "auto" and result.feasible
    optimum = planar_optimum(s).length
    assert optimum < result.length < 1.002 * optimum
    assert np.array_equal(result.path[0], s.start) and np.array_equal(result.path[-1], s.goal)
    assert np.all(np.linalg.norm(np.diff(result.path, axis=0), axis=1) <= 0.5 + 1e-9)
    gap = polyline_clearance(result.path, s.nfz_centers, s.nfz_radii)
    assert gap >= required_clearance(s)
    exported = export_mission(result.path, result.scenario, ExportSettings(), False)
    assert exported.report.min_clearance >= s.clearance


def test_3d_default_is_feasible_and_shorter_than_the_swarm():
    s = parse_scenario(scene(nfz=[{"center": [50, 50, 15], "radius": 12},
                                  {"center": [30, 25, 10], "radius": 6}]))
    result = plan(s)
    swarm = plan(s, algorithm="npso", seed=1)
    assert result.feasible and result.curve == "route"
    assert result.length <= swarm.length
    assert polyline_clearance(result.path, s.nfz_centers, s.nfz_radii) >= required_clearance(s)
    assert np.all(result.path >= s.bounds_min) and np.all(result.path <= s.bounds_max)


def test_no_planar_path_is_said_to_exist_none(write_scene):
    result = plan(parse_scenario(walled_scene()))
    assert not result.feasible and "no feasible path exists" in result.reason
    run = CliRunner().invoke(main, ["plan", str(write_scene(walled_scene())), "-q"])
    assert run.exit_code == 3
    assert "no feasible path exists in the plane" in run.stderr
    assert "(exact tangent-graph search)" in run.stderr  # the proof
    # with a mission file the track margin joins the clearance, and the message says so
    # (issue 15: it called 2.5 m "the 2.5 m clearance")
    out = write_scene(walled_scene()).with_name("m.plan")
    run = CliRunner().invoke(main, ["plan", str(write_scene(walled_scene())), "-q", "-o",
                                    str(out)])
    assert run.exit_code == 3
    assert "inflated by the required 2.5 m + 2 cm rounding margin" in run.stderr
    assert "the required 2.5 m is 1 m clearance + 1.5 m track margin" in run.stderr


def test_3d_without_an_exact_route_takes_the_lattice_route(monkeypatch):
    s = parse_scenario(scene(nfz=[{"center": [50, 50, 15], "radius": 12},
                                  {"center": [30, 25, 10], "radius": 6}]))
    planes = plan(s)
    monkeypatch.setattr(auto, "best_plane_route", lambda *args: None)
    monkeypatch.setattr(auto, "cruise_route", lambda *args, **kwargs: NO_ROUTE)
    result = plan(s)
    assert result.feasible and result.curve == "lattice"
    assert planes.length <= result.length < 1.05 * planes.length
    assert polyline_clearance(result.path, s.nfz_centers, s.nfz_radii) >= required_clearance(s)


def test_3d_without_exact_or_lattice_route_falls_back_to_npso_restarts(monkeypatch):
    import uavplan.planning.lattice as lattice

    monkeypatch.setattr(auto, "best_plane_route", lambda *args: None)
    monkeypatch.setattr(auto, "cruise_route", lambda *args, **kwargs: NO_ROUTE)
    monkeypatch.setattr(lattice, "lattice_route",
                        lambda scenario, inflate: lattice.LatticeRoute(None, 1.0, "none"))
    s = parse_scenario(scene(planner={"particles": 20, "iterations": 30, "seed": 1}))
    result = plan(s)
    assert result.algorithm == "auto" and result.feasible
    assert result.curve.startswith("npso-restart-")


def test_3d_wall_says_no_path_was_found_not_that_none_exists(monkeypatch):
    monkeypatch.setattr(auto, "FALLBACK_RESTARTS", 1)  # one n-PSO try only
    wall = [{"center": [x, 50, z], "radius": 8} for x in range(0, 101, 10)
            for z in range(0, 41, 10)]
    s = parse_scenario(scene(start=[50, 10, 15], goal=[50, 90, 15], nfz=wall,
                             planner={"particles": 10, "iterations": 5, "seed": 1}))
    result = plan(s, climb=False, landing=False)
    assert not result.feasible
    # the lattice proves nothing (a gap finer than its cells may hold a path): "found"
    assert result.reason.startswith("no feasible path found (a ")
    assert "exists" not in result.reason and "separate free regions" not in result.reason


@pytest.mark.parametrize("algorithm", ["npso", "auto"])
def test_cli_default_is_auto_and_npso_stays_the_papers(write_scene, tmp_path, algorithm):
    out = tmp_path / "path.json"
    args = ["plan", str(write_scene(scene())), "-q", "-o", str(out)]
    args += ["-a", algorithm] if algorithm == "npso" else []
    assert CliRunner().invoke(main, args).exit_code == 0
    doc = json.loads(out.read_text())
    assert doc["algorithm"] == algorithm and doc["feasible"] is True
    assert len(doc["history"]["best_cost"]) == (40 if algorithm == "npso" else 0)


def test_a_gap_narrower_than_the_route_margin_is_still_threaded():
    # two zones 2 x (10 + 1 + 0.035) m apart: the 5 cm route margin closes the gap, the
    # 2 cm the exporter needs does not
    gap = 10 + 1 + 0.035
    s = parse_scenario(scene(bounds={"min": [0, 0, 10], "max": [100, 30, 10]},
                             start=[5, 15, 10], goal=[95, 15, 10],
                             nfz=[{"center": [50, 15 - gap, 10], "radius": 10},
                                  {"center": [50, 15 + gap, 10], "radius": 10},
                                  {"center": [50, -20, 10], "radius": 30},
                                  {"center": [50, 50, 10], "radius": 30}]))
    assert auto.plane_route(s, inflate=auto.ROUTE_INFLATE) is None
    result = plan(s)
    assert result.feasible
    assert polyline_clearance(result.path, s.nfz_centers, s.nfz_radii) >= required_clearance(s)


@pytest.mark.parametrize("planar", [True, False])
def test_a_start_3_cm_from_the_clearance_still_gets_a_route(planar):
    # the start sits 3 cm outside the clearance: inside the 5 cm route margin
    z = 10 if planar else 20
    bounds = {"min": [0, 0, 10], "max": [100, 100, 10]} if planar else None
    data = scene(start=[20, 50, z], goal=[90, 50, z],
                 nfz=[{"center": [20 + 1 + 8 + 0.03, 50, z], "radius": 8}], clearance=1.0)
    if bounds:
        data["bounds"] = bounds
    s = parse_scenario(data)
    result = plan(s, climb=False, landing=False)
    assert result.feasible and result.curve == "route"


def test_a_slow_machine_gets_the_same_route(monkeypatch):
    """Budgets are counted, not timed: a clock running 1,000x fast changes nothing."""
    data = scene(nfz=[{"shape": "cylinder", "center": [50, 50], "radius": 12, "ceiling": 35},
                      {"shape": "prism", "polygon": [[20, 20], [35, 22], [30, 40]],
                       "ceiling": 25},
                      {"center": [70, 75, 15], "radius": 8}])
    s = parse_scenario(data)
    normal = plan(s)
    import time

    real = time.perf_counter
    monkeypatch.setattr(time, "perf_counter", lambda: 1000.0 * real())
    slow = plan(s)
    assert slow.feasible and np.array_equal(slow.path, normal.path)


# Issue 15 item 5, the audit's two scenes: the lattice saw prisms as their bounding
# spheres, so it called the start "boxed in" beside a slot of 2 x 2.30 m between two
# prisms (2.02 m needed: 0.5 m clearance + 1.5 m ArduPilot track margin + 2 cm rounding)
# and under a wall whose floor leaves a 3.6 m gap above the ground.
_SLOT = [{"shape": "prism", "polygon": [[-10, 49], [47.7, 49], [47.7, 51], [-10, 51]]},
         {"shape": "prism", "polygon": [[52.3, 49], [110, 49], [110, 51], [52.3, 51]]}]
_UNDER = [{"shape": "prism", "polygon": [[-10, 49], [110, 49], [110, 51], [-10, 51]],
           "floor": 3.6}]


@pytest.mark.parametrize("nfz", [_SLOT, _UNDER], ids=["slot", "gap-under-a-floor"])
def test_a_path_through_a_slot_just_wide_enough_is_flown_not_called_boxed_in(
        write_scene, monkeypatch, nfz):
    # the lattice alone: no plane or cruise route, no n-PSO restart
    monkeypatch.setattr(auto, "best_plane_route", lambda *args: None)
    monkeypatch.setattr(auto, "cruise_route", lambda *args, **kwargs: NO_ROUTE)
    monkeypatch.setattr(auto, "FALLBACK_RESTARTS", 0)
    path = write_scene(scene(bounds={"min": [0, 0, 0], "max": [100, 100, 30]},
                             start=[20, 45, 10], goal=[80, 56, 12], nfz=nfz,
                             clearance=0.5))
    route = path.with_name("path.json")
    run = CliRunner().invoke(main, ["plan", str(path), "-q", "-o", str(route)])
    assert run.exit_code == 0, run.stderr  # was exit 3, "separate free regions"
    assert json.loads(route.read_text())["curve"] == "lattice"  # was an n-PSO restart's
    out = path.with_name("m.waypoints")
    run = CliRunner().invoke(main, ["plan", str(path), "-q", "-o", str(out)])
    assert run.exit_code == 0, run.stderr
    check = CliRunner().invoke(main, ["check", str(out), str(path)])
    assert check.exit_code == 0, check.output
