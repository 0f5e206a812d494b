"""Plan a path through a scenario: the public :func:`plan` (``uavplan.plan``).

The scenario's algorithm picks the planner: ``auto`` (the default) is the exact-route
pipeline of :mod:`uavplan.planning.auto`; ``npso``, ``wpso`` and ``cpso`` are the paper's
swarms in :mod:`uavplan.planning.swarm`, imported only when one runs (numpy's swarm
machinery and scipy.interpolate, ~1 s of start-up the default pipeline does without).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..world.scenario import Scenario
from .auto import plan_auto
from .flyable import check_columns
from .result import PlanResult

if TYPE_CHECKING:
    from .pso import Progress

__all__ = ["PlanResult", "plan"]


def plan(
    scenario: Scenario,
    algorithm: str | None = None,
    particles: int | None = None,
    iterations: int | None = None,
    seed: int | None = None,
    handles: int | None = None,
    samples: int | None = None,
    progress: Progress | None = None,
    climb: bool = True,
    landing: bool = True,
) -> PlanResult:
    """Plan a path; arguments left ``None`` come from the scenario's planner settings.

    The same scenario, settings and seed give the same result. Before planning,
    the vertical climb to the start (``climb``, flown by every mission) and the
    landing descent at the goal (``landing``, flown by ``--end land``) must clear
    every zone: otherwise :class:`~uavplan.planning.flyable.BlockedColumnError` (exit 2).
    ``feasible`` means the mission exported from ``path`` passes its flown-leg check.
    """
    scenario = scenario.with_planner(algorithm=algorithm, particles=particles,
                                     iterations=iterations, seed=seed, handles=handles,
                                     samples=samples)
    if scenario.planner.algorithm == "auto":
        check_columns(scenario, climb=climb, landing=landing)
        return plan_auto(scenario, progress)
    from .swarm import plan_swarm

    return plan_swarm(scenario, progress=progress, climb=climb, landing=landing)
