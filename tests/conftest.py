"""Shared fixtures: small scenario dicts and files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest


def scene(**changes) -> dict:
    """A small valid 3D scenario dict; ``changes`` replace top-level keys."""
    data = {
        "name": "unit",
        "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": {"min": [0, 0, 0], "max": [100, 100, 40]},
        "start": [5, 5, 10],
        "goal": [95, 90, 20],
        "nfz": [{"center": [50, 50, 15], "radius": 12}],
        "clearance": 1.0,
        "planner": {"particles": 30, "iterations": 40},
    }
    data.update(changes)
    return data


def walled_scene() -> dict:
    """A planar scene whose goal a wall of overlapping zones cuts off: no feasible path."""
    wall = [{"center": [x, 50, 15], "radius": 8} for x in range(0, 101, 10)]
    return scene(bounds={"min": [0, 0, 15], "max": [100, 100, 15]},
                 start=[50, 10, 15], goal=[50, 90, 15], nfz=wall)


@pytest.fixture
def write_scene(tmp_path: Path):
    """Write a scenario (dict or raw text) to a file and return its path."""

    def write(content, name: str = "scene.json") -> Path:
        path = tmp_path / name
        text = content if isinstance(content, str) else json.dumps(content)
        path.write_text(text)
        return path

    return write
