"""Exceptions that carry a one-line message and the CLI exit code they map to.

Exit codes (stable, for scripts):
    0  success (feasible path / safe mission / verified upload)
    1  unexpected internal error
    2  bad input: invalid scenario, malformed mission file, bad option or URL
    3  no feasible path found
    4  unsafe mission: a flown leg violates an NFZ or the bounds
    5  vehicle rejected the mission (NACK)
    6  timeout: no vehicle, or the link died
    7  verification mismatch: the read-back differs from the file
"""

from __future__ import annotations


class UavplanError(Exception):
    """Base class: ``str(err)`` is a complete one-line message."""

    exit_code = 1


class InputError(UavplanError):
    """Invalid user input: scenario, mission file, option or URL."""

    exit_code = 2


class ScenarioError(InputError):
    """A scenario file is unreadable or invalid."""


class OutputError(InputError):
    """An output path cannot be written (missing or read-only folder, name too long)."""


class NoFeasiblePathError(UavplanError):
    """The planner found no path that clears every NFZ and stays in bounds."""

    exit_code = 3


class UnsafeMissionError(UavplanError):
    """A straight leg of a mission violates an NFZ margin or the bounds."""

    exit_code = 4


class VehicleRejectedError(UavplanError):
    """The vehicle answered with a MISSION_ACK other than MAV_MISSION_ACCEPTED."""

    exit_code = 5


class LinkTimeoutError(UavplanError):
    """No vehicle answered, or the link went silent mid-transfer."""

    exit_code = 6


class VerificationError(UavplanError):
    """The mission read back from the vehicle differs from the one sent."""

    exit_code = 7
