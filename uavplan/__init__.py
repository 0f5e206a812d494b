"""uavplan: PSO path planning for drones, exported as autopilot missions."""

from .planner import PlanResult, plan
from .scenario import Scenario, load_scenario, parse_scenario

__all__ = ["PlanResult", "Scenario", "load_scenario", "parse_scenario", "plan"]
