"""Path to checked mission: build the items, prove every flown leg safe, add the fence."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..world.scenario import Scenario
from .build import build_mission
from .fence import exclusion_fence
from .item import MAV_CMD_NAV_WAYPOINT
from .model import Mission
from .safety import SafetyReport, ensure_safe
from .settings import ExportSettings


@dataclass
class MissionExport:
    """A mission that passed the flown-leg check, and what the caller should tell the user."""

    mission: Mission
    report: SafetyReport
    fence_skipped: list[int] = field(default_factory=list)  # zones whose cylinder legs enter

    def warnings(self) -> list[str]:
        """One line per caveat: unchecked RTL, fence zones left out, corner cutting."""
        lines = list(self.report.notes)
        if self.fence_skipped:
            zones = ", ".join(self.report.zone_label(i) for i in self.fence_skipped)
            lines.append(f"fence: not exported, as the mission flies over or under them and"
                         f" an exclusion circle forbids that: {zones}")
        waypoints = [i for i in self.mission.items if i.command == MAV_CMD_NAV_WAYPOINT]
        radius = max((item.param2 for item in waypoints), default=0.0)
        if radius > self.report.required and math.isfinite(self.report.min_clearance):
            lines.append(f"acceptance radius {radius:g} m exceeds the clearance"
                         f" {self.report.required:g} m: a vehicle cutting corners may come"
                         " closer to a zone than the checked legs")
        return lines


def export_mission(
    path: np.ndarray, scenario: Scenario, settings: ExportSettings, geofence: bool = False
) -> MissionExport:
    """Mission for ``path`` (n, 3) local ENU m; raises UnsafeMissionError before any write.

    With ``geofence`` the zones no leg enters become exclusion circles in ``fence``.
    """
    mission = build_mission(path, scenario, settings)
    report = ensure_safe(mission, scenario)
    skipped: list[int] = []
    if geofence:
        mission.fence, skipped = exclusion_fence(report.route, scenario)
    return MissionExport(mission, report, skipped)
