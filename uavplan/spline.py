"""Cubic B-spline paths through start, handle points and goal.

Nodes are parameterised uniformly on [0, 1] (start at 0, goal at 1). For a fixed
node count the interpolating spline is linear in the node coordinates, so
sampling it is one matrix product: ``samples = basis @ nodes``. The swarm uses
that to evaluate every particle at once; the final path uses scipy's
``splprep`` with the paper's smoothing factor.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.interpolate import make_interp_spline, splev, splprep

SMOOTHING = 0.2  # splprep ``s``, from the paper (Sect. 3.3), m^2
_ENDPOINT_WEIGHT = 100.0  # holds the smoothed ends within ~5 mm of start and goal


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


def smooth_path(nodes: np.ndarray, n_samples: int, smoothing: float = SMOOTHING) -> np.ndarray:
    """Sample the ``splprep(s=smoothing)`` cubic spline through ``nodes`` (n, d), metres.

    Uses the same uniform parameters as :func:`interpolation_basis`; start and
    goal are weighted heavily and then returned exactly.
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
    samples = np.column_stack(splev(np.linspace(0.0, 1.0, n_samples), tck))
    samples[0], samples[-1] = nodes[0], nodes[-1]
    return samples
