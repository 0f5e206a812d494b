"""Cubic B-spline paths through start, handle points and goal.

Nodes are parameterised uniformly on [0, 1] (start at 0, goal at 1). For a fixed
node count the interpolating spline is linear in the node coordinates, so
sampling it is one matrix product: ``samples = basis @ nodes``. The swarm uses
that to evaluate every particle at once; the final path uses scipy's
``splprep`` with the paper's smoothing factor.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from scipy.interpolate import make_interp_spline, splev, splprep

SMOOTHING = 0.2  # splprep ``s``, from the paper (Sect. 3.3), m^2
_ENDPOINT_WEIGHT = 100.0  # holds the smoothed ends within ~5 mm of start and goal
_ARC_OVERSAMPLING = 8  # parameter-uniform points per output point when measuring length


def _degree(n_nodes: int) -> int:
    return min(3, n_nodes - 1)


def node_parameters(n_nodes: int) -> np.ndarray:
    """Uniform spline parameters of ``n_nodes`` nodes on [0, 1]."""
    return np.linspace(0.0, 1.0, n_nodes)


def interpolation_basis(n_nodes: int, n_samples: int) -> np.ndarray:
    """Matrix (n_samples, n_nodes) mapping nodes to samples of their interpolating spline.

    Row 0 is [1, 0, ...] and the last row [..., 0, 1], so samples start at the
    first node and end at the last. Cubic (not-a-knot) when ``n_nodes >= 4``.
    """
    spline = make_interp_spline(node_parameters(n_nodes), np.eye(n_nodes), k=_degree(n_nodes))
    basis = spline(np.linspace(0.0, 1.0, n_samples))
    basis[0], basis[-1] = 0.0, 0.0
    basis[0, 0] = basis[-1, -1] = 1.0
    return basis


def smoothed_curve(nodes: np.ndarray, smoothing: float = SMOOTHING) -> Callable:
    """The ``splprep(s=smoothing)`` cubic spline through ``nodes`` (n, d) as ``u -> (len(u), d)``.

    Start and goal are weighted heavily (held within ~5 mm), on the uniform node
    parameters of :func:`interpolation_basis`.
    """
    n = nodes.shape[0]
    weights = np.ones(n)
    weights[[0, -1]] = _ENDPOINT_WEIGHT
    with warnings.catch_warnings():
        # FITPACK warns when it stops a hair short of fp = s; the spline is still valid.
        warnings.simplefilter("ignore", RuntimeWarning)
        tck, _ = splprep(
            list(nodes.T), u=node_parameters(n), w=weights, s=smoothing, k=_degree(n), quiet=1
        )
    return lambda u: np.column_stack(splev(u, tck))


def interpolating_curve(nodes: np.ndarray) -> Callable:
    """The interpolating spline the swarm optimises (the one behind
    :func:`interpolation_basis`) through ``nodes`` (n, d), as ``u -> (len(u), d)``."""
    return make_interp_spline(node_parameters(len(nodes)), nodes, k=_degree(len(nodes)))


def arc_length_samples(curve: Callable, n_samples: int) -> np.ndarray:
    """``n_samples`` points of ``curve`` (u in [0, 1]) evenly spaced along its length.

    The length is measured on ``_ARC_OVERSAMPLING`` times as many parameter-uniform
    points; the spacing is even to well under 1 %. The first and last points are
    ``curve(0)`` and ``curve(1)``.
    """
    fine_u = np.linspace(0.0, 1.0, max(_ARC_OVERSAMPLING * n_samples, 1000))
    fine = curve(fine_u)
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(fine, axis=0), axis=1))])
    if along[-1] <= 0.0:
        return np.repeat(fine[:1], n_samples, axis=0)
    u = np.interp(np.linspace(0.0, along[-1], n_samples), along, fine_u)
    u[0], u[-1] = 0.0, 1.0
    return curve(u)


def densify(points: np.ndarray, spacing: float) -> np.ndarray:
    """The same polyline with points added on its segments so that no gap exceeds ``spacing``.

    Every original point is kept: the polyline, as a set, is unchanged.
    """
    steps = np.diff(points, axis=0)
    pieces = np.maximum(np.ceil(np.linalg.norm(steps, axis=1) / spacing), 1).astype(int)
    owner = np.repeat(np.arange(len(steps)), pieces)
    first = np.cumsum(pieces) - pieces
    fraction = (np.arange(len(owner)) - first[owner]) / pieces[owner]
    dense = points[owner] + fraction[:, None] * steps[owner]
    return np.vstack([dense, points[-1:]])
