"""Upload verification: the read-back must equal what was sent, item by item."""

from __future__ import annotations

from dataclasses import replace

from ..errors import VerificationError
from ..mission.item import MissionItem

FIELDS = (
    "seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4",
    "x", "y", "z", "mission_type",
)


def verify_items(sent: list[MissionItem], read_back: list[MissionItem], kind: str) -> None:
    """Raise :class:`VerificationError` naming the first item that differs.

    ``kind`` is "mission", "fence" or "rally"; items use the model's numbering (seq
    from 0, no home). Comparison is :meth:`MissionItem.same_as`: lat/lon exact,
    altitude and params within float tolerance, NaN equal to NaN.
    """
    for index, (ours, theirs) in enumerate(zip(sent, read_back, strict=False)):
        if not ours.same_as(theirs):
            raise VerificationError(
                f"verification failed: {kind} item {index} differs on the vehicle"
                f" ({describe_difference(ours, theirs)})"
            )
    if len(read_back) != len(sent):
        first = min(len(sent), len(read_back))
        raise VerificationError(
            f"verification failed: vehicle holds {len(read_back)} {kind} items,"
            f" {len(sent)} were sent (first differing item is {first})"
        )


def describe_difference(ours: MissionItem, theirs: MissionItem) -> str:
    """``field sent→vehicle`` for every field outside tolerance, e.g. ``z 10.0→12.0``."""
    parts = [
        f"{name} {getattr(ours, name)!r}→{getattr(theirs, name)!r}"
        for name in FIELDS
        if not ours.same_as(replace(ours, **{name: getattr(theirs, name)}))
    ]
    return ", ".join(parts)
