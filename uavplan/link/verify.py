"""Upload verification: the vehicle must hold what was sent, item by item.

Each item is compared at the resolution the autopilot stores it
(:mod:`uavplan.link.storage`): lat/lon exact, altitude within 1 mm after the
autopilot's rounding, params within float32 precision, NaN equal to NaN.
"""

from __future__ import annotations

from ..core.errors import VerificationError
from ..mission.item import MissionItem
from .storage import differences


def verify_items(
    sent: list[MissionItem], read_back: list[MissionItem], kind: str, autopilot: str,
    mission_type: int,
) -> None:
    """Raise :class:`VerificationError` naming the first item the vehicle holds differently.

    ``kind`` is "mission", "fence" or "rally"; items use the model's numbering (seq
    from 0, no home); ``autopilot`` is "ardupilot", "px4" or "generic".
    """
    for index, (ours, theirs) in enumerate(zip(sent, read_back, strict=False)):
        changed = differences(ours, theirs, autopilot, mission_type)
        if changed:
            raise VerificationError(
                f"verification failed: {kind} item {index} differs on the vehicle"
                f" ({', '.join(changed)})"
            )
    if len(read_back) != len(sent):
        first = min(len(sent), len(read_back))
        raise VerificationError(
            f"verification failed: vehicle holds {len(read_back)} {kind} items,"
            f" {len(sent)} were sent (first differing item is {first})"
        )
