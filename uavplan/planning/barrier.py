"""Proof that a planar scenario has no path: the inflated zones wall start off from goal.

In a planar scenario (bounds flat in z) every zone cuts the plane in a region that a
path keeping ``need`` m from the zone must avoid: a sphere the open disc of radius
sqrt((r + need)^2 - dz^2), a cylinder or prism its footprint grown by
sqrt(need^2 - gap^2) (``gap`` the plane's height gap to floor..ceiling). A grid of
square cells over the bounds marks a cell *blocked* only when it lies wholly inside
one such region (discs: its farthest corner inside; prisms: GEOS ``contains`` of the
grown polygon, whose vertices lie on the true offset curve, so it is inside the
truth). Any path is a chain of 8-connected cells none of which is blocked (each holds
a point of the path), so when start and goal fall in different 8-connected pieces of
the unblocked cells (scipy.ndimage.label), no path exists.
"""

from __future__ import annotations

import numpy as np
import shapely

SHRINK = 1e-6  # m the regions are taken inside the truth, against rounding
MAX_CELLS = 4_000_000  # grid cells at most
CELLS_PER_RADIUS = 6  # grid cells per smallest region radius, about


def walls_off(scenario, need: float) -> bool:
    """Whether the zones, inflated by ``need`` m, separate start from goal in the plane
    of the planar ``scenario``'s bounds: True is a proof that no path exists."""
    from scipy import ndimage

    z = float(scenario.bounds_min[2])
    zones = scenario.zones
    centers, radii = [np.zeros((0, 2))], [np.zeros(0)]
    s = zones.spheres
    if len(s.index):
        square = (s.radii + need) ** 2 - (s.centers[:, 2] - z) ** 2
        keep = square > 0
        centers.append(s.centers[keep, :2])
        radii.append(np.sqrt(square[keep]) - SHRINK)
    grown = []
    for shape in (zones.cylinders, zones.prisms):
        if not len(shape.index):
            continue
        gap = np.maximum(np.maximum(shape.floors - z, z - shape.ceilings), 0.0)
        keep = gap < need if need > 0 else gap <= 0
        grow = np.sqrt(np.maximum(need * need - gap * gap, 0.0)) - SHRINK
        if shape is zones.cylinders:
            centers.append(shape.centers[keep])
            radii.append(shape.radii[keep] + grow[keep])
        else:
            for i in np.flatnonzero(keep):
                grown.append(shapely.buffer(shapely.Polygon(shape.vertices[i, :shape.counts[i]]),
                                            grow[i]))
    centers, radii = np.concatenate(centers), np.concatenate(radii)
    keep = radii > 0
    centers, radii = centers[keep], radii[keep]
    if not len(radii) and not grown:
        return False
    low, high = scenario.bounds_min[:2].astype(float), scenario.bounds_max[:2].astype(float)
    extent = np.maximum(high - low, 1e-9)
    smallest = float(radii.min()) if len(radii) else float(extent.max()) / 200
    h = max(smallest / CELLS_PER_RADIUS, float(np.sqrt(extent.prod() / MAX_CELLS)))
    shape = np.maximum(np.ceil(extent / h).astype(int), 1)
    edges_x = low[0] + h * np.arange(shape[0] + 1)
    edges_y = low[1] + h * np.arange(shape[1] + 1)
    blocked = np.zeros(shape, bool)
    if len(radii):
        i0 = np.clip(np.floor((centers[:, 0] - radii - low[0]) / h).astype(int), 0, shape[0])
        i1 = np.clip(np.ceil((centers[:, 0] + radii - low[0]) / h).astype(int), 0, shape[0])
        j0 = np.clip(np.floor((centers[:, 1] - radii - low[1]) / h).astype(int), 0, shape[1])
        j1 = np.clip(np.ceil((centers[:, 1] + radii - low[1]) / h).astype(int), 0, shape[1])
        nx, ny = i1 - i0, j1 - j0
        total = nx * ny
        disc = np.repeat(np.arange(len(radii)), total)
        offset = np.arange(int(total.sum())) - np.repeat(np.cumsum(total) - total, total)
        ci = i0[disc] + offset // np.maximum(ny[disc], 1)
        cj = j0[disc] + offset % np.maximum(ny[disc], 1)
        fx = np.maximum(np.abs(centers[disc, 0] - edges_x[ci]),
                        np.abs(centers[disc, 0] - edges_x[ci + 1]))
        fy = np.maximum(np.abs(centers[disc, 1] - edges_y[cj]),
                        np.abs(centers[disc, 1] - edges_y[cj + 1]))
        inside = fx * fx + fy * fy < radii[disc] ** 2
        blocked[ci[inside], cj[inside]] = True
    for polygon in grown:
        x0, y0, x1, y1 = polygon.bounds
        ii = np.arange(max(int((x0 - low[0]) // h), 0), min(int((x1 - low[0]) // h) + 1,
                                                             shape[0]))
        jj = np.arange(max(int((y0 - low[1]) // h), 0), min(int((y1 - low[1]) // h) + 1,
                                                             shape[1]))
        gi, gj = np.meshgrid(ii, jj, indexing="ij")
        boxes = shapely.box(edges_x[gi], edges_y[gj], edges_x[gi + 1], edges_y[gj + 1])
        inside = shapely.contains_properly(polygon, boxes)
        blocked[gi[inside], gj[inside]] = True
    labels, _ = ndimage.label(~blocked, structure=np.ones((3, 3), bool))

    def cell(p) -> tuple[int, int]:
        k = np.clip(np.floor((np.asarray(p[:2], float) - low) / h).astype(int), 0, shape - 1)
        return int(k[0]), int(k[1])

    start, goal = labels[cell(scenario.start)], labels[cell(scenario.goal)]
    return bool(start == 0 or goal == 0 or start != goal)
