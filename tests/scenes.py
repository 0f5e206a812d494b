"""Seeded random scenes the planner has never seen."""

from __future__ import annotations

import numpy as np


def random_scene(seed: int, n_nfz: int = 45, size=(400.0, 400.0, 80.0), clearance=2.0) -> dict:
    """A scenario dict: ``n_nfz`` spheres (radius 8-30 m) scattered over ``size`` (m).

    Start and goal sit near opposite corners, outside every zone plus clearance.
    """
    rng = np.random.default_rng(seed)
    size = np.asarray(size, float)
    start = np.array([0.05, 0.05, 0.2]) * size
    goal = np.array([0.95, 0.92, 0.3]) * size
    zones = []
    while len(zones) < n_nfz:
        center = rng.uniform([0, 0, 0], size)
        radius = float(rng.uniform(8, 30))
        far = [np.linalg.norm(p - center) > radius + clearance + 1 for p in (start, goal)]
        if all(far):
            zones.append({"center": np.round(center, 2).tolist(), "radius": round(radius, 2)})
    return {
        "name": f"random-{seed}",
        "origin": {"lat": -35.363261, "lon": 149.165230, "alt": 584.0},
        "bounds": {"min": [0, 0, 0], "max": size.tolist()},
        "start": start.tolist(),
        "goal": goal.tolist(),
        "nfz": zones,
        "clearance": clearance,
    }
