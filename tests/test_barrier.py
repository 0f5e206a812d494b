"""The planar barrier proof (uavplan.planning.barrier.walls_off): a closed wall is proven,
a wall with a gap wider than needed is not (and a path goes through it), and whenever it
claims a proof, shapely's union of the inflated regions agrees that it separates start
from goal within the bounds."""

from __future__ import annotations

import numpy as np
import shapely
from click.testing import CliRunner
from conftest import scene
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan.cli import main
from uavplan.planning.barrier import walls_off
from uavplan.planning.flyable import required_clearance
from uavplan.planning.planner import plan
from uavplan.world.scenario import parse_scenario

PLANE = 15.0
# A 200 m square; the start inside a ring of 500 spheres (r 0.3 m, 0.63 m apart) around
# (100, 100): inflated by 1 m clearance + 2 cm they overlap, so the ring is closed, and
# the corridor search gives up (more than its 400 discs) before the barrier decides.
RING = [[100 + 50 * np.cos(a), 100 + 50 * np.sin(a)]
        for a in np.linspace(0, 2 * np.pi, 500, endpoint=False)]


def _ring(gap_deg: float = 0.0) -> dict:
    """The ring scene; ``gap_deg`` > 0 removes the spheres within that angle of east."""
    angles = np.degrees(np.linspace(0, 2 * np.pi, 500, endpoint=False))
    kept = [c for c, a in zip(RING, angles, strict=True)
            if min(a, 360 - a) > gap_deg / 2] if gap_deg else RING
    return scene(bounds={"min": [0, 0, PLANE], "max": [200, 200, PLANE]},
                 start=[100, 100, PLANE], goal=[190, 190, PLANE],
                 nfz=[{"center": [x, y, PLANE], "radius": 0.3} for x, y in kept])


def test_a_closed_ring_is_proven_and_plan_exits_3_saying_no_path_exists(write_scene):
    s = parse_scenario(_ring())
    assert walls_off(s, required_clearance(s))
    run = CliRunner().invoke(main, ["plan", str(write_scene(_ring())), "-q"])
    assert run.exit_code == 3
    assert "no feasible path exists in the plane" in run.stderr
    assert "(a grid of cells wholly inside the inflated zones)" in run.stderr  # the proof


def test_a_gap_wider_than_needed_is_no_proof_and_a_path_goes_through_it():
    # 6 degrees of the 50 m ring: about 5.2 m of arc without spheres; the gap between the
    # inflated discs beside it is about 2.3 m, the path needs only a line through it.
    s = parse_scenario(_ring(gap_deg=6.0))
    need = required_clearance(s)
    assert not walls_off(s, need)
    result = plan(s)
    assert result.feasible
    assert s.zones.polyline_clearance(result.path, near=need) >= need
    # the path leaves the ring through the gap (east), not through a closed part
    out = np.hypot(result.path[:, 0] - 100, result.path[:, 1] - 100)
    k = int(np.argmax(out > 50))
    assert abs(np.degrees(np.arctan2(result.path[k, 1] - 100, result.path[k, 0] - 100))) < 3


def _separated(bounds: float, start, goal, discs, polygons, need: float) -> bool:
    """Independent judge: the bounds square minus the union of the inflated regions
    (discs of radius r + need, polygons grown by need; circles as 1,024-gons inside the
    truth, so the free set is if anything too large) leaves start and goal apart."""
    regions = [shapely.Point(x, y).buffer(r + need, quad_segs=256) for x, y, r in discs]
    regions += [shapely.Polygon(p).buffer(need, quad_segs=256) for p in polygons]
    free = shapely.box(0, 0, bounds, bounds).difference(shapely.union_all(regions))
    parts = list(getattr(free, "geoms", [free]))
    a, b = shapely.Point(start), shapely.Point(goal)
    home = [k for k, part in enumerate(parts) if part.covers(a)]
    away = [k for k, part in enumerate(parts) if part.covers(b)]
    return not home or not away or not set(home) & set(away)


_disc = st.tuples(st.floats(0, 40), st.floats(0, 40), st.floats(1.0, 7.0))
_box = st.tuples(st.floats(0, 36), st.floats(0, 36), st.floats(1.0, 8.0), st.floats(1.0, 8.0))


# A wall across the square: nine discs 5 m apart in x, each shifted up to 2 m in y, of
# radius 1-3.5 m; with need 0.5-3 m some gaps close and some stay open, near the threshold.
_wall = st.tuples(st.floats(12, 28), st.lists(st.tuples(st.floats(-2, 2), st.floats(1.0, 3.5)),
                                              min_size=9, max_size=9))


@settings(max_examples=80, deadline=None, derandomize=True)
@given(discs=st.lists(_disc, max_size=8), wall=st.none() | _wall,
       boxes=st.lists(_box, max_size=3), need=st.floats(0.5, 3.0))
def test_every_claimed_proof_is_confirmed_by_shapely(discs, wall, boxes, need):
    start, goal = (2.0, 2.0), (38.0, 38.0)
    if wall is not None:
        discs = discs + [(5.0 * k, wall[0] + dy, r) for k, (dy, r) in enumerate(wall[1])]
    ends = shapely.MultiPoint([start, goal])  # the scenario refuses ends within clearance 1
    discs = [d for d in discs if shapely.distance(ends, shapely.Point(d[:2])) > d[2] + 1.01]
    polygons = [[[x, y], [x + w, y], [x + w, y + h], [x, y + h]] for x, y, w, h in boxes]
    polygons = [p for p in polygons if shapely.distance(ends, shapely.Polygon(p)) > 1.01]
    nfz = [{"center": [x, y, PLANE], "radius": r} for x, y, r in discs]
    nfz += [{"shape": "prism", "polygon": p, "ceiling": 60.0} for p in polygons]
    s = parse_scenario(scene(bounds={"min": [0, 0, PLANE], "max": [40, 40, PLANE]},
                             start=[*start, PLANE], goal=[*goal, PLANE], nfz=nfz))
    if walls_off(s, need):
        assert _separated(40.0, start, goal, discs, polygons, need)
