"""Missions: MAVLink mission items and the files that hold them."""

from .item import MissionItem
from .model import Mission

__all__ = ["Mission", "MissionItem"]
