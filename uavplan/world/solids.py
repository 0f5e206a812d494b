"""Vertical solids: cylinders and prisms (a footprint from ``floor`` to ``ceiling``), with
exact, vectorised distances from straight segments.

In the scenario's local ENU metres: a **cylinder** has a centre (x, y) and a radius, a
**prism** a simple polygon (x, y vertices, either orientation); the ceiling (z, m) may be
``inf``. Both are products (footprint x [floor, ceiling]), so the distance of a point is
``hypot(footprint distance, height gap)``. A segment is cut at the floor and ceiling
planes: on the part between them the distance is the plan-view distance to the footprint
(closed form: a disc, or the polygon's edges plus a crossing test); on the parts above
the ceiling (below the floor) it is the distance to the cap, attained at a part's end or
on the cap's rim — for a polygon the segment-segment distance to its edges (closed
form), for a disc the minimum of a convex function of the segment parameter, found by
golden-section search to 1e-10 of the segment length and reported that much lower, so it
never exceeds the truth. Depths of the deepest point (``deepest``): closed forms for
cylinders and convex prisms; for other prisms the exact crossings of the depth's terms
(see :meth:`Prisms.deepest`), each depth taken at a point of the segment.

Scenes without cylinders or prisms never import this module
(:class:`uavplan.world.zones.Zones` makes their empty sets on demand).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .spheres import circle_outline, segment_squared_distances

_EDGE_CHUNK = 1 << 21  # (pair, edge) entries per block of the prism distances
_GOLDEN_STEPS = 52  # golden-section steps: bracket 0.618**52 ~ 1.4e-11 of the segment
_GOLDEN_SLACK = 1e-10  # of the segment length: reported below the found minimum
_DEEP_SAMPLES = 9  # depths sampled along a segment before the exact candidates


# --- elementwise geometry (broadcasting arrays, last axis = coordinates) -------------


def point_segment_distance(p, a, b) -> np.ndarray:
    """Distance from points ``p`` to segments a->b (broadcast, last axis 2 or 3)."""
    if p.shape[-1] == 2 and a.shape[-1] == 2:  # plan view, per component: no reductions
        dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
        px, py = p[..., 0] - a[..., 0], p[..., 1] - a[..., 1]
        dd = dx * dx + dy * dy
        t = (px * dx + py * dy) / np.where(dd > 0.0, dd, np.inf)  # a point: t = 0
        np.clip(t, 0.0, 1.0, out=t)
        px -= t * dx
        py -= t * dy
        return np.sqrt(px * px + py * py)
    d = b - a
    dd = (d * d).sum(axis=-1)
    t = np.clip(np.divide(((p - a) * d).sum(axis=-1), dd, out=np.zeros(np.broadcast(dd, p[..., 0]
                                                                                    ).shape),
                          where=dd > 0.0), 0.0, 1.0)
    off = p - a - t[..., None] * d
    return np.sqrt((off * off).sum(axis=-1))


def segment_segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Distance between 3D segments p1->q1 and p2->q2 (broadcast arrays (..., 3)).

    The closest pair of Ericson, *Real-Time Collision Detection* 5.1.9: the unclamped
    line parameter s, then t from s, clamped, and s again from the clamped t; points
    and parallel segments included.
    """
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = (d1 * d1).sum(axis=-1)
    e = (d2 * d2).sum(axis=-1)
    f = (d2 * r).sum(axis=-1)
    c = (d1 * r).sum(axis=-1)
    b = (d1 * d2).sum(axis=-1)
    shape = np.broadcast(a, e, b).shape
    a, e, b, c, f = (np.broadcast_to(x, shape) for x in (a, e, b, c, f))
    denom = a * e - b * b
    tiny = 1e-300
    s = np.where(denom > 1e-12 * np.maximum(a * e, tiny),
                 np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0), 0.0)
    t = np.where(e > tiny, (b * s + f) / np.where(e > tiny, e, 1.0), 0.0)
    safe_a = np.where(a > tiny, a, 1.0)
    s = np.where(t < 0.0, np.where(a > tiny, np.clip(-c / safe_a, 0.0, 1.0), 0.0), s)
    s = np.where(t > 1.0, np.where(a > tiny, np.clip((b - c) / safe_a, 0.0, 1.0), 0.0), s)
    t = np.clip(t, 0.0, 1.0)
    off = r + s[..., None] * d1 - t[..., None] * d2
    return np.sqrt((off * off).sum(axis=-1))


def _segment_polygon_2d(a, b, v, w) -> np.ndarray:
    """Plan-view distance (P,), m, from segments a->b (P, 2) to polygon regions v->w (P, V, 2):
    0 when the segment meets the region (an end inside, or it crosses an edge).

    The edges must form a closed ring, each ending where the next one starts (``w[:, j]``
    is ``v[:, j + 1]``, the last ``v[:, 0]``; zero-length padding edges at ``v[:, 0]``
    included), as :meth:`Prisms._edges` gives them: every edge end is then an edge start,
    so the vertices' distances to the segment are taken once, and the segment's side of
    edge end j is its side of edge start j + 1. The terms the crossing tests, the edge
    distances and the inside test share are formed once; minima are taken of squares
    (the square root is monotonic, so this changes no digit).
    """
    ex, ey = w[..., 0] - v[..., 0], w[..., 1] - v[..., 1]  # (P, V) edge vectors
    sx, sy = (b[:, 0] - a[:, 0])[:, None], (b[:, 1] - a[:, 1])[:, None]  # segment vectors
    edge_square = ex * ex + ey * ey
    edge_square = np.where(edge_square > 0.0, edge_square, np.inf)  # a point: t = 0
    ss = sx * sx + sy * sy
    ss = np.where(ss > 0.0, ss, np.inf)
    # The segment's ends relative to each edge start: the crossing and inside tests and
    # the end-to-edge distances all use them.
    ax, ay = a[:, 0, None] - v[..., 0], a[:, 1, None] - v[..., 1]
    bx, by = b[:, 0, None] - v[..., 0], b[:, 1, None] - v[..., 1]
    side = sx * ay - sy * ax  # minus the segment's side of edge start j (o1 negated)
    crosses = (side * np.roll(side, -1, axis=1) < 0) & ((ex * ay - ey * ax) * (ex * by - ey * bx)
                                                        < 0)
    meets = crosses.any(axis=1) | _inside_from(a[:, 0, None], ax, ay, v, ex, ey)
    out = np.zeros(len(a))
    rest = np.flatnonzero(~meets)  # only segments that miss the region need the distance
    if len(rest) < len(a):
        ax, ay, bx, by, ex, ey, edge_square = (x[rest] for x in (ax, ay, bx, by, ex, ey,
                                                                  edge_square))
        sx, sy, ss = sx[rest], sy[rest], ss[rest]
    if len(rest):
        # The nearest of the ends to the edges, and of the edge starts (the vertices) to
        # the segment: squared distances, as :func:`point_segment_distance` forms them.
        near = _clamped_square(ax, ay, ex, ey, edge_square)
        np.minimum(near, _clamped_square(bx, by, ex, ey, edge_square), out=near)
        np.minimum(near, _clamped_square(-ax, -ay, sx, sy, ss), out=near)
        out[rest] = np.sqrt(near.min(axis=1))
    return out


def _clamped_square(px, py, dx, dy, dd) -> np.ndarray:
    """Squared distance from offsets (px, py) to segments (0, 0)->(dx, dy) whose squared
    lengths are ``dd`` (inf for points), as :func:`point_segment_distance` forms it."""
    t = (px * dx + py * dy) / dd
    np.clip(t, 0.0, 1.0, out=t)
    px = px - t * dx
    py = py - t * dy
    px *= px
    py *= py
    px += py
    return px


def _inside_from(px, ax, ay, v, ex, ey) -> np.ndarray:
    """Whether points at x ``px`` (P, 1) are inside polygons, by the crossing number of a
    ray towards +x (a point on an edge may go either way; callers add the edge distance),
    given their offsets ax, ay (P, V) from the starts ``v`` of a ring of edges (see
    :func:`_segment_polygon_2d`) of vectors ex, ey (P, V). Edge j's end is below the point
    when edge j + 1's start is."""
    below = ay < 0.0  # the point is below edge start j: exactly v_y > p_y
    cond = below != np.roll(below, -1, axis=1)
    x = v[..., 0] + ay * ex / np.where(cond, ey, 1.0)
    return (np.count_nonzero(cond & (px < x), axis=1) % 2) == 1


def _point_ring(p, v, w) -> tuple[np.ndarray, np.ndarray]:
    """Whether 2D points ``p`` (P, 2) are inside rings of edges v->w (P, V, 2) (see
    :func:`_segment_polygon_2d`; :func:`_inside_from`), and their distances (P,), m, to
    the edges."""
    ex, ey = w[..., 0] - v[..., 0], w[..., 1] - v[..., 1]
    dd = ex * ex + ey * ey
    ax, ay = p[:, 0, None] - v[..., 0], p[:, 1, None] - v[..., 1]
    inside = _inside_from(p[:, 0, None], ax, ay, v, ex, ey)
    near = _clamped_square(ax, ay, ex, ey, np.where(dd > 0.0, dd, np.inf))
    return inside, np.sqrt(near.min(axis=1))


def _roots(qa, qb, qc) -> list[np.ndarray]:
    """Both roots of qa t^2 + qb t + qc = 0, elementwise (NaN where there is none; the one
    root of a linear equation where qa = 0), by the cancellation-free form."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(qb * qb - 4.0 * qa * qc)
        q = -0.5 * (qb + np.where(qb < 0.0, -disc, disc))
        return [q / qa, qc / q]


def _within(gx: np.ndarray, gy: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every (i, j) with ``gx[i] == gy[j]``, for group numbers gx, gy sorted, in [0, n)."""
    cx, cy = np.bincount(gx, minlength=n), np.bincount(gy, minlength=n)
    sx, sy = np.cumsum(cx) - cx, np.cumsum(cy) - cy
    total = cx * cy
    g = np.repeat(np.arange(n), total)
    offset = np.arange(int(total.sum())) - np.repeat(np.cumsum(total) - total, total)
    return sx[g] + offset // cy[g], sy[g] + offset % cy[g]


def _crossings(start, d, above, below, v, ex, ey, edge, vertex, wanted, inward, window,
               lipschitz) -> tuple[np.ndarray, np.ndarray]:
    """Parameters t where two of a segment's depth terms cross (see :meth:`Prisms.deepest`):
    flat (pair, t) arrays, only those with t0 < t < t1 where the terms' common value is
    above ``best``, at most ``bound`` (``window``: four (P,) arrays) and at most the
    depth's Lipschitz bound from its samples (``lipschitz``: parameters and depths (P, S),
    segment lengths (P,): the depth changes by at most the distance moved); at a
    breakpoint of the depth the depth is that value, so no other can give a depth above
    ``best``.

    Segments start at ``start`` (P, 2) (prism frame) with steps ``d`` (P, 3); ``above`` and
    ``below`` (P,) their start's height above the floor and below the ceiling; ``v`` (P, V,
    2) edge starts with vectors ex, ey; ``edge`` and ``vertex`` (P, V) the edges' lines and
    the (reflex) vertices taking part; ``wanted`` (P,) the segments to do; ``inward``
    (P,) +1 for counter-clockwise polygons, -1 for clockwise ones. Lines are terms
    alpha + beta t (signed distances to the edges' lines, positive inside, and the two
    heights), vertices squared distances A t^2 + B t + C. Where the depth's nearest
    point changes from one edge's interior to another's, both signed distances are the
    depth, so the two are equal (not opposite); a convex vertex is never the nearest
    point of a point inside, so only reflex vertices are sites."""
    n = len(start)
    pe, ke = np.nonzero(edge)
    length = np.sqrt(ex[pe, ke] ** 2 + ey[pe, ke] ** 2) * inward[pe]
    nx, ny = -ey[pe, ke] / length, ex[pe, ke] / length
    ox, oy = start[pe, 0] - v[pe, ke, 0], start[pe, 1] - v[pe, ke, 1]
    zp = np.flatnonzero(wanted)
    line_pair = np.concatenate([pe, zp, zp])
    alpha = np.concatenate([nx * ox + ny * oy, above[zp], below[zp]])
    beta = np.concatenate([nx * d[pe, 0] + ny * d[pe, 1], d[zp, 2], -d[zp, 2]])
    order = np.argsort(line_pair, kind="stable")
    line_pair, alpha, beta = line_pair[order], alpha[order], beta[order]
    ok = np.isfinite(alpha)  # an infinite ceiling is no term
    line_pair, alpha, beta = line_pair[ok], alpha[ok], beta[ok]
    pv, kv = np.nonzero(vertex)
    ux, uy = start[pv, 0] - v[pv, kv, 0], start[pv, 1] - v[pv, kv, 1]
    qa = d[pv, 0] ** 2 + d[pv, 1] ** 2
    qb = 2.0 * (d[pv, 0] * ux + d[pv, 1] * uy)
    qc = ux * ux + uy * uy
    t0, t1, best, bound = window
    pairs, ts = [], []

    at, depth, length = lipschitz

    def add(pair, t, value):
        keep = np.flatnonzero((t > t0[pair]) & (t < t1[pair]) & (value > best[pair])
                              & (value <= bound[pair]))
        pair, t, value = pair[keep], t[keep], value[keep]
        reach = (depth[pair] + np.abs(t[:, None] - at[pair]) * length[pair, None]).min(axis=1)
        keep = value <= reach * (1.0 + 1e-9) + 1e-9
        pairs.append(pair[keep])
        ts.append(t[keep])

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        i, j = _within(line_pair, line_pair, n)
        i, j = i[i < j], j[i < j]
        t = (alpha[j] - alpha[i]) / (beta[i] - beta[j])
        add(line_pair[i], t, alpha[i] + beta[i] * t)
        i, j = _within(line_pair, pv, n)
        for t in _roots(beta[i] ** 2 - qa[j], 2.0 * alpha[i] * beta[i] - qb[j],
                        alpha[i] ** 2 - qc[j]):
            add(line_pair[i], t, alpha[i] + beta[i] * t)
        i, j = _within(pv, pv, n)
        i, j = i[i < j], j[i < j]
        t = (qc[j] - qc[i]) / (qb[i] - qb[j])
        add(pv[i], t, np.sqrt(np.maximum((qa[i] * t + qb[i]) * t + qc[i], 0.0)))
    return np.concatenate(pairs), np.concatenate(ts)


def _height_gap(z, floor, ceiling) -> np.ndarray:
    return np.maximum(np.maximum(floor - z, z - ceiling), 0.0)


def _part(az, dz, level, above: bool) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval [t0, t1] of segments z = az + t dz, t in [0, 1], with z >= level
    (``above``) or z <= level; empty when t0 > t1."""
    with np.errstate(divide="ignore", invalid="ignore"):
        cut = (level - az) / dz
    rising = dz > 0
    falling = dz < 0
    if above:
        t0 = np.where(rising, np.maximum(cut, 0.0), 0.0)
        t1 = np.where(falling, np.minimum(cut, 1.0), 1.0)
        flat_in = az >= level
    else:
        t0 = np.where(falling, np.maximum(cut, 0.0), 0.0)
        t1 = np.where(rising, np.minimum(cut, 1.0), 1.0)
        flat_in = az <= level
    empty = (dz == 0) & ~flat_in
    t0 = np.where(np.isnan(t0), 0.0, t0)
    t1 = np.where(np.isnan(t1), 1.0, t1)
    return np.where(empty, 2.0, t0), np.where(empty, -1.0, t1)


def _slab(az, dz, floor, ceiling) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval of segments between ``floor`` and ``ceiling``."""
    a0, a1 = _part(az, dz, floor, above=True)
    b0, b1 = _part(az, dz, ceiling, above=False)
    return np.maximum(a0, b0), np.minimum(a1, b1)


def _chunks(n: int, per: int):
    step = max(1, _EDGE_CHUNK // max(per, 1))
    for first in range(0, n, step):
        yield slice(first, min(first + step, n))


@dataclass(frozen=True, eq=False)
class Cylinders:
    """Vertical cylinders: centres (k, 2), radii, floors and ceilings (k,) (ceiling may be inf)."""

    index: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    floors: np.ndarray
    ceilings: np.ndarray
    kind = "cylinder"

    @classmethod
    def empty(cls) -> Cylinders:
        return cls(np.zeros(0, np.intp), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))

    def take(self, keep: np.ndarray) -> Cylinders:
        return Cylinders(self.index[keep], self.centers[keep], self.radii[keep],
                         self.floors[keep], self.ceilings[keep])

    def clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        n, k = len(a), len(self.radii)
        seg = np.repeat(np.arange(n), k)
        zone = np.tile(np.arange(k), n)
        return self.pair_clearance(a[seg], b[seg], zone).reshape(n, k)

    def point_distance(self, p, zone) -> np.ndarray:
        """Distance (P,) of points ``p`` (P, 3) to cylinders ``zone`` (P,), 0 inside."""
        rho = np.hypot(p[:, 0] - self.centers[zone, 0], p[:, 1] - self.centers[zone, 1])
        return np.hypot(np.maximum(rho - self.radii[zone], 0.0),
                        _height_gap(p[:, 2], self.floors[zone], self.ceilings[zone]))

    def depth(self, p, zone) -> np.ndarray:
        """How deep (P,) points ``p`` are inside cylinders ``zone``: 0 outside."""
        rho = np.hypot(p[:, 0] - self.centers[zone, 0], p[:, 1] - self.centers[zone, 1])
        inner = np.minimum(self.radii[zone] - rho,
                           np.minimum(p[:, 2] - self.floors[zone], self.ceilings[zone] - p[:, 2]))
        return np.maximum(inner, 0.0)

    def pair_distance(self, a, b, zone) -> np.ndarray:
        """Exact distance (P,) from segments a->b (P, 3) to the solid cylinders ``zone``."""
        c, r = self.centers[zone], self.radii[zone]
        lo, hi = self.floors[zone], self.ceilings[zone]
        d = b - a
        t0, t1 = _slab(a[:, 2], d[:, 2], lo, hi)
        inside = t0 <= t1
        best = np.full(len(a), np.inf)
        if inside.any():  # between floor and ceiling: plan-view distance to the disc
            i = np.flatnonzero(inside)
            p = a[i, :2] + t0[i, None] * d[i, :2]
            q = a[i, :2] + t1[i, None] * d[i, :2]
            best[i] = np.maximum(point_segment_distance(c[i], p, q) - r[i], 0.0)
        whole = inside & (t0 <= 0.0) & (t1 >= 1.0)
        rest = np.flatnonzero(~whole)  # parts above the ceiling or below the floor
        if len(rest):
            best[rest] = np.minimum(best[rest], self._golden(a[rest], d[rest], zone[rest]))
        return best

    def _golden(self, a, d, zone) -> np.ndarray:
        """min over t of the convex point distance (m) along a + t d, never above the truth.

        The point distance is :meth:`point_distance`'s, with the cylinders' values gathered
        once rather than at each of the search's steps."""
        g = (math.sqrt(5.0) - 1.0) / 2.0
        (ax, ay, az), (dx, dy, dz) = a.T, d.T
        cx, cy = self.centers[zone].T
        r, lo, hi = self.radii[zone], self.floors[zone], self.ceilings[zone]

        def f(t):
            x = ax + t * dx
            x -= cx
            y = ay + t * dy
            y -= cy
            plan = np.hypot(x, y)
            plan -= r
            np.maximum(plan, 0.0, out=plan)
            z = az + t * dz
            return np.hypot(plan, _height_gap(z, lo, hi))

        lo_t, hi_t = np.zeros(len(a)), np.ones(len(a))
        x1, x2 = hi_t - g, lo_t + g
        f1, f2 = f(x1), f(x2)
        for _ in range(_GOLDEN_STEPS):
            left = f1 <= f2  # the minimum is in [lo_t, x2]
            hi_t = np.where(left, x2, hi_t)
            lo_t = np.where(left, lo_t, x1)
            width = g * (hi_t - lo_t)
            new = np.where(left, hi_t - width, lo_t + width)
            fn = f(new)
            x1, x2, f1, f2 = (np.where(left, new, x2), np.where(left, x1, new),
                              np.where(left, fn, f2), np.where(left, f1, fn))
        found = np.minimum(np.minimum(f(lo_t), f(hi_t)), np.minimum(f1, f2))
        found = np.minimum(found, np.minimum(f(np.zeros(len(a))), f(np.ones(len(a)))))
        length = np.sqrt((d * d).sum(axis=1))
        return np.maximum(found - _GOLDEN_SLACK * length - 1e-12, 0.0)

    def deepest(self, a, b, zone) -> np.ndarray:
        """Depth (P,), m, of the deepest point of segments a->b (P, 3) in cylinders ``zone``:
        0 when a segment does not enter. Exact: the depth min(r - rho, z - floor,
        ceiling - z) is concave along a segment (a minimum of concave functions of its
        parameter), so its maximum over the part between floor and ceiling is at an end of
        that part, at the plan view's closest approach to the axis (where r - rho peaks) or
        where two of the three terms cross (closed form); the depth is taken at all of them."""
        c, r = self.centers[zone], self.radii[zone]
        lo, hi = self.floors[zone], self.ceilings[zone]
        d = b - a
        t0, t1 = _slab(a[:, 2], d[:, 2], lo, hi)
        t0, t1 = np.clip(t0, 0.0, 1.0), np.clip(t1, 0.0, 1.0)
        off = a[:, :2] - c
        plan_square = np.einsum("ij,ij->i", d[:, :2], d[:, :2])  # rho^2 = A t^2 + B t + C
        half_b = np.einsum("ij,ij->i", d[:, :2], off)
        square = np.einsum("ij,ij->i", off, off)
        with np.errstate(divide="ignore", invalid="ignore"):
            candidates = [-half_b / plan_square, (lo + hi - 2.0 * a[:, 2]) / (2.0 * d[:, 2])]
            for alpha, beta in ((a[:, 2] - lo, d[:, 2]), (hi - a[:, 2], -d[:, 2])):
                # r - rho = alpha + beta t:  rho^2 = (r - alpha - beta t)^2
                gap = r - alpha
                candidates += _roots(plan_square - beta * beta, 2.0 * (half_b + beta * gap),
                                     square - gap * gap)
        best = np.maximum(self.depth(a, zone), self.depth(b, zone))
        for t in [t0, t1, *candidates]:
            t = np.where(np.isfinite(t), np.clip(t, t0, t1), t0)
            np.maximum(best, self.depth(a + t[:, None] * d, zone), out=best)
        return np.where(t0 <= t1, best, 0.0)

    def pair_clearance(self, a, b, zone, exact: bool = True) -> np.ndarray:
        """Signed clearance (P,): distance, minus the depth of the deepest point inside
        (in closed form, so exact whatever ``exact`` says; see :meth:`Prisms.pair_clearance`)."""
        dist = self.pair_distance(a, b, zone)
        deep = np.zeros(len(a))
        i = np.flatnonzero(dist <= 0.0)
        if len(i):
            deep[i] = self.deepest(a[i], b[i], zone[i])
        return dist - deep

    def footprint_gap(self, a, b) -> np.ndarray:
        return np.sqrt(segment_squared_distances(a[:, :2], b[:, :2], self.centers)) - self.radii

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        r = self.radii[:, None]
        low = np.column_stack([self.centers - r, self.floors])
        high = np.column_stack([self.centers + r, self.ceilings])
        return low, high

    def sizes(self) -> np.ndarray:
        """A length per solid (m) that scales the swarm's depth penalty: the radius."""
        return self.radii

    def outlines(self) -> list[np.ndarray]:
        return [circle_outline(c, r) for c, r in zip(self.centers, self.radii, strict=True)]

    def limits(self) -> np.ndarray:
        return np.column_stack([self.floors, self.ceilings])

    def to_dicts(self) -> list[dict]:
        return [_limited({"shape": "cylinder", "center": c.tolist(), "radius": float(r)}, f, h)
                for c, r, f, h in zip(self.centers, self.radii, self.floors, self.ceilings,
                                      strict=True)]


@dataclass(frozen=True, eq=False)
class Prisms:
    """Polygon prisms. ``vertices`` (k, V, 2) counter-clockwise, each padded to V by
    repeating its last vertex (a zero-length edge changes no distance or crossing);
    ``counts`` (k,) the real vertex counts; floors and ceilings (k,)."""

    index: np.ndarray
    vertices: np.ndarray
    counts: np.ndarray
    floors: np.ndarray
    ceilings: np.ndarray
    kind = "prism"

    @classmethod
    def empty(cls) -> Prisms:
        return cls(np.zeros(0, np.intp), np.zeros((0, 3, 2)), np.zeros(0, np.intp), np.zeros(0),
                   np.zeros(0))

    @classmethod
    def from_polygons(cls, index, polygons, floors, ceilings) -> Prisms:
        if not polygons:
            return cls.empty()
        width = max(len(p) for p in polygons)
        vertices = np.empty((len(polygons), width, 2))
        for i, p in enumerate(polygons):
            vertices[i, :len(p)] = p
            vertices[i, len(p):] = p[-1]
        return cls(np.asarray(index, np.intp), vertices,
                   np.array([len(p) for p in polygons], np.intp),
                   np.asarray(floors, float), np.asarray(ceilings, float))

    def take(self, keep: np.ndarray) -> Prisms:
        """The prisms ``keep`` picks, padded only to their own largest vertex count."""
        counts = self.counts[keep]
        width = int(counts.max()) if len(counts) else self.vertices.shape[1]
        return Prisms(self.index[keep], self.vertices[keep][:, :width], counts,
                      self.floors[keep], self.ceilings[keep])

    @cached_property
    def _groups(self) -> tuple[np.ndarray, np.ndarray, list[Prisms]]:
        """Prisms grouped by vertex count within 2x (3-4, 5-8, 9-16, ...), so a few large
        polygons do not pad every small one: group (k,), position in it (k,), groups."""
        level = np.ceil(np.log2(np.maximum(self.counts, 3))).astype(np.intp)
        levels = np.unique(level)
        group = np.searchsorted(levels, level)
        position = np.empty(len(level), np.intp)
        subsets = []
        for g in range(len(levels)):
            members = np.flatnonzero(group == g)
            position[members] = np.arange(len(members))
            subsets.append(self.take(members))
        return group, position, subsets

    def groups(self) -> list[Prisms]:
        """The prisms as sets of similar vertex counts (one set when they all are)."""
        return self._groups[2] if len(self._groups[2]) > 1 else [self]

    @cached_property
    def _pad(self) -> np.ndarray:
        """(k, V) bool: padding places, after each polygon's last real vertex."""
        return np.arange(self.vertices.shape[1])[None, :] >= self.counts[:, None]

    @cached_property
    def _padded(self) -> np.ndarray:
        """(k, V, 2) edge starts; padding places hold the first vertex (zero-length edges)."""
        return np.where(self._pad[..., None], self.vertices[:, :1], self.vertices)

    @cached_property
    def _next(self) -> np.ndarray:
        """(k, V, 2) edge ends: the next vertex; the last real edge closes to the first."""
        nxt = np.roll(self._padded, -1, axis=1)
        closing = np.arange(self.vertices.shape[1])[None, :] >= self.counts[:, None] - 1
        return np.where(closing[..., None], self.vertices[:, :1], nxt)

    @cached_property
    def _centroids(self) -> np.ndarray:
        """(k, 2) a point per prism that local computations are relative to (rounding)."""
        return 0.5 * (self.vertices.min(axis=1) + self.vertices.max(axis=1))

    @cached_property
    def _local(self) -> tuple[np.ndarray, np.ndarray]:
        """(k, V, 2) edge starts and ends (m) relative to each prism's centroid."""
        cen = self._centroids[:, None]
        return self._padded - cen, self._next - cen

    @cached_property
    def _hold(self) -> np.ndarray:
        """(k,) squared radius (m^2) of a disc about the centroid holding the polygon, grown
        by far more than rounding: a point outside it is outside the polygon."""
        v = self._local[0]
        reach = np.sqrt((v * v).sum(axis=2).max(axis=1))
        return (reach * (1.0 + 1e-12) + 1e-9) ** 2

    @cached_property
    def _inward(self) -> np.ndarray:
        """(k,) +1 for counter-clockwise polygons, -1 for clockwise ones."""
        v, w = self._padded, self._next
        return np.where((v[..., 0] * w[..., 1] - w[..., 0] * v[..., 1]).sum(axis=1) < 0.0,
                        -1.0, 1.0)

    @cached_property
    def _reflex(self) -> np.ndarray:
        """(k, V) bool: reflex vertices (interior angle above 180 degrees)."""
        v, w = self._padded, self._next
        e = w - v
        count = self.counts[:, None]
        j = np.arange(self.vertices.shape[1])[None, :]
        before = np.take_along_axis(e, ((j - 1) % count)[..., None], axis=1)
        turn = before[..., 0] * e[..., 1] - before[..., 1] * e[..., 0]
        return (turn * self._inward[:, None] < 0.0) & (j < count)

    def _edges(self, zone) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edge starts and ends (P, V, 2) relative to the centroids (P, 2) of prisms ``zone``."""
        v, w = self._local
        return v[zone], w[zone], self._centroids[zone]

    def point_distance(self, p, zone) -> np.ndarray:
        """Distance (P,), m, of points ``p`` (P, 3) to prisms ``zone`` (P,), 0 inside."""
        v, w, cen = self._edges(zone)
        inside, edge = _point_ring(p[:, :2] - cen, v, w)
        plan = np.where(inside, 0.0, edge)
        return np.hypot(plan, _height_gap(p[:, 2], self.floors[zone], self.ceilings[zone]))

    def depth(self, p, zone) -> np.ndarray:
        """How deep (P,), m, points ``p`` (P, 3) are inside prisms ``zone``: 0 outside. Only
        points strictly between floor and ceiling and in the disc of :attr:`_hold` are
        tested against the polygon; every other one is outside."""
        out = np.zeros(len(p))
        lo, hi = self.floors[zone], self.ceilings[zone]
        q = p[:, :2] - self._centroids[zone]
        maybe = np.flatnonzero((p[:, 2] > lo) & (p[:, 2] < hi)
                               & (np.einsum("ij,ij->i", q, q) <= self._hold[zone]))
        for part in _chunks(len(maybe), self.vertices.shape[1]):
            i = maybe[part]
            v, w, _ = self._edges(zone[i])
            inside, edge = _point_ring(q[i], v, w)
            inner = np.minimum(edge, np.minimum(p[i, 2] - lo[i], hi[i] - p[i, 2]))
            out[i] = np.where(inside, np.maximum(inner, 0.0), 0.0)
        return out

    def pair_distance(self, a, b, zone) -> np.ndarray:
        """Exact distance (P,), m, from segments a->b (P, 3) to the solid prisms ``zone``."""
        out = np.empty(len(a))
        for part in _chunks(len(a), 4 * self.vertices.shape[1]):
            out[part] = self._pair_distance(a[part], b[part], zone[part])
        return out

    def _pair_distance(self, a, b, zone) -> np.ndarray:
        cen = self._centroids[zone]
        lo, hi = self.floors[zone], self.ceilings[zone]
        a = np.column_stack([a[:, :2] - cen, a[:, 2]])
        b = np.column_stack([b[:, :2] - cen, b[:, 2]])
        d = b - a
        best = np.full(len(a), np.inf)
        t0, t1 = _slab(a[:, 2], d[:, 2], lo, hi)
        i = np.flatnonzero(t0 <= t1)  # between floor and ceiling: plan view
        if len(i):
            v, w, _ = self._edges(zone[i])
            p = a[i, :2] + t0[i, None] * d[i, :2]
            q = a[i, :2] + t1[i, None] * d[i, :2]
            best[i] = _segment_polygon_2d(p, q, v, w)
        for level, above in ((hi, True), (lo, False)):  # above the ceiling, below the floor
            s0, s1 = _part(a[:, 2], d[:, 2], level, above)
            i = np.flatnonzero((s0 <= s1) & np.isfinite(level) & (best > 0.0))
            if not len(i):
                continue
            v, w, _ = self._edges(zone[i])
            p = a[i] + s0[i, None] * d[i]
            q = a[i] + s1[i, None] * d[i]
            cap = level[i, None, None]
            v3 = np.concatenate([v, np.broadcast_to(cap, v.shape[:2] + (1,))], axis=2)
            w3 = np.concatenate([w, np.broadcast_to(cap, w.shape[:2] + (1,))], axis=2)
            rim = segment_segment_distance(p[:, None], q[:, None], v3, w3).min(axis=1)
            ends = np.minimum(self._local_point_distance(p, v, w, lo[i], hi[i]),
                              self._local_point_distance(q, v, w, lo[i], hi[i]))
            best[i] = np.minimum(best[i], np.minimum(rim, ends))
        return best

    @staticmethod
    def _local_point_distance(p, v, w, lo, hi) -> np.ndarray:
        inside, edge = _point_ring(p[:, :2], v, w)
        return np.hypot(np.where(inside, 0.0, edge), _height_gap(p[:, 2], lo, hi))

    def pair_clearance(self, a, b, zone, exact: bool = True) -> np.ndarray:
        """Signed clearance (P,) of segment a[p]->b[p] to prism zone[p]; each group of
        similar vertex counts in one pass. ``exact`` False: the depth of a non-convex
        prism's deepest point only bounded from below (:meth:`deepest`) — the swarm's
        steering penalty, never a clearance judgement; every value >= 0 is the same."""
        group, position, subsets = self._groups
        if len(subsets) == 1:
            return self._pair_clearance(a, b, zone, exact)
        out = np.empty(len(a))
        for g, subset in enumerate(subsets):
            sel = np.flatnonzero(group[zone] == g)
            if len(sel):
                out[sel] = subset._pair_clearance(a[sel], b[sel], position[zone[sel]], exact)
        return out

    def _pair_clearance(self, a, b, zone, exact: bool) -> np.ndarray:
        """Distance (m) minus the depth of the deepest point (:meth:`deepest`), taken only
        where the segment meets the prism (distance 0), and the end's depth where
        a + (b - a) does not give b back in the prism's frame (the part between floor and
        ceiling may then end a rounding short of an end inside)."""
        dist = self.pair_distance(a, b, zone)
        cen = self._centroids[zone]
        start, end = a[:, :2] - cen, b[:, :2] - cen
        back = (start + (end - start) == end).all(axis=1)
        meets = dist <= 0.0
        deep = np.zeros(len(a))
        i = np.flatnonzero(meets)
        if len(i):
            deep[i] = self.deepest(a[i], b[i], zone[i], exact)
        i = np.flatnonzero(~meets & ~back)
        if len(i):
            deep[i] = self.depth(b[i], zone[i])
        return dist - deep

    def deepest(self, a, b, zone, exact: bool = True) -> np.ndarray:
        """Depth (P,), m, of the deepest point of segments a->b (P, 3) in prisms ``zone``
        (:meth:`depth`: the distance to the solid's boundary; 0 when a segment does not
        enter), convex or not.

        Along a segment the depth is the least of convex functions of its parameter (the
        plan-view distances to the edges) and two linear ones (the heights above the floor
        and below the ceiling), so its maximum is at an end of the part between floor and
        ceiling or where two of them cross: for each edge the distance is that to its
        line or to one of its ends, and those crossings have closed forms (linear, or a
        quadratic between a line and a vertex). Only edges within an upper bound of the
        depth (at each point no farther than every edge's farther end distance) of the
        segment can be nearest anywhere on it, so only their crossings are candidates, and
        only those whose value exceeds the depth found at nine samples; the depth is taken
        at each surviving candidate and the best kept. With ``exact`` False, non-convex
        prisms get only the deepest of the ends and those samples: a lower bound, at most
        the distance between two samples below the truth (the swarm's steering)."""
        out = np.zeros(len(a))
        convex = self._convex[zone]
        i = np.flatnonzero(convex)
        for part in _chunks(len(i), (self.vertices.shape[1] + 2) ** 2):
            out[i[part]] = self._deepest_convex(a[i[part]], b[i[part]], zone[i[part]])
        i = np.flatnonzero(~convex)
        deepest = self._deepest if exact else self._sampled_deepest
        for part in _chunks(len(i), 4 * self.vertices.shape[1]):
            out[i[part]] = deepest(a[i[part]], b[i[part]], zone[i[part]])
        return out

    @cached_property
    def _convex(self) -> np.ndarray:
        """(k,) bool: convex polygons (no reflex vertex)."""
        return ~self._reflex.any(axis=1)

    def _deepest_convex(self, a, b, zone) -> np.ndarray:
        """:meth:`deepest` for convex prisms, in closed form: inside, the depth is the least
        of the signed distances to the edges' lines and the two heights, all linear in the
        segment parameter t, so its maximum over [t0, t1] (the part between floor and
        ceiling) is a linear programme in one variable. By its duality the maximum is the
        least of: each rising term at t1, each falling term at t0, each constant term, and
        the value where each rising term meets each falling one."""
        lo, hi = self.floors[zone], self.ceilings[zone]
        d = b - a
        t0, t1 = _slab(a[:, 2], d[:, 2], lo, hi)
        t0, t1 = np.clip(t0, 0.0, 1.0), np.clip(t1, 0.0, 1.0)
        v, w, cen = self._edges(zone)
        ex, ey = w[..., 0] - v[..., 0], w[..., 1] - v[..., 1]
        length = np.sqrt(ex * ex + ey * ey)
        real = length > 0.0
        scale = np.where(real, length, 1.0) * self._inward[zone, None]
        nx, ny = -ey / scale, ex / scale
        ox = (a[:, 0] - cen[:, 0])[:, None] - v[..., 0]
        oy = (a[:, 1] - cen[:, 1])[:, None] - v[..., 1]
        alpha = np.column_stack([np.where(real, nx * ox + ny * oy, np.inf), a[:, 2] - lo,
                                 hi - a[:, 2]])
        beta = np.column_stack([np.where(real, nx * d[:, 0, None] + ny * d[:, 1, None], 0.0),
                                d[:, 2], -d[:, 2]])
        beta = np.where(np.isfinite(alpha), beta, 0.0)  # no ceiling, padding: no term
        rising, falling = beta > 0.0, beta < 0.0
        with np.errstate(invalid="ignore"):
            best = np.min(np.where(rising, alpha + beta * t1[:, None],
                                   np.where(falling, alpha + beta * t0[:, None], alpha)), axis=1)
            ai, bi = alpha[:, :, None], beta[:, :, None]
            aj, bj = alpha[:, None, :], beta[:, None, :]
            meet = ai + bi * ((aj - ai) / np.where(rising[:, :, None] & falling[:, None, :],
                                                   bi - bj, np.inf))
        meet = np.where(rising[:, :, None] & falling[:, None, :], meet, np.inf)
        best = np.minimum(best, meet.min(axis=(1, 2)))
        return np.where(t0 <= t1, np.maximum(best, 0.0), 0.0)

    def _sampled(self, a, b, zone) -> tuple[np.ndarray, ...]:
        """The part between floor and ceiling (parameters t0, t1 (P,), whether it is
        there), :data:`_DEEP_SAMPLES` parameters evenly over it with their depths (P, S),
        and the deepest of those and the ends' depths (P,)."""
        lo, hi = self.floors[zone], self.ceilings[zone]
        t0, t1 = _slab(a[:, 2], b[:, 2] - a[:, 2], lo, hi)
        t0, t1 = np.clip(t0, 0.0, 1.0), np.clip(t1, 0.0, 1.0)
        enters = t0 <= t1
        t1 = np.where(enters, t1, t0)
        samples = t0[:, None] + (t1 - t0)[:, None] * np.linspace(0.0, 1.0, _DEEP_SAMPLES)
        sampled = self._depth_at(a, b - a, zone, samples)
        best = sampled.max(axis=1)
        best = np.maximum(best, np.maximum(self.depth(a, zone), self.depth(b, zone)))
        return t0, t1, enters, samples, sampled, best

    def _sampled_deepest(self, a, b, zone) -> np.ndarray:
        """:meth:`deepest`'s lower bound from the ends and the samples only."""
        *_, enters, _, _, best = self._sampled(a, b, zone)
        return np.where(enters, best, 0.0)

    def _deepest(self, a, b, zone) -> np.ndarray:
        lo, hi = self.floors[zone], self.ceilings[zone]
        d = b - a
        t0, t1, enters, samples, sampled, best = self._sampled(a, b, zone)
        v, w, cen = self._edges(zone)
        start = a[:, :2] - cen
        p, q = start + t0[:, None] * d[:, :2], start + t1[:, None] * d[:, :2]
        ex, ey = w[..., 0] - v[..., 0], w[..., 1] - v[..., 1]
        edge_square = ex * ex + ey * ey
        real = edge_square > 0.0
        edge_square = np.where(real, edge_square, np.inf)
        far = np.maximum(_clamped_square(p[:, 0, None] - v[..., 0], p[:, 1, None] - v[..., 1],
                                         ex, ey, edge_square),
                         _clamped_square(q[:, 0, None] - v[..., 0], q[:, 1, None] - v[..., 1],
                                         ex, ey, edge_square))
        bound = np.sqrt(np.where(real, far, np.inf).min(axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):  # where the heights are equal
            level = (lo + hi - 2.0 * a[:, 2]) / (2.0 * d[:, 2])
        level = np.where(np.isfinite(level), np.clip(level, t0, t1), t0)
        height = np.max([np.minimum(a[:, 2] + t * d[:, 2] - lo, hi - a[:, 2] - t * d[:, 2])
                         for t in (t0, t1, level)], axis=0)
        bound = np.minimum(bound, height) * (1.0 + 1e-9) + 1e-9
        flat = np.zeros(p.shape[:1] + (1, 1))
        near = segment_segment_distance(
            np.concatenate([p, flat[:, 0]], axis=1)[:, None],
            np.concatenate([q, flat[:, 0]], axis=1)[:, None],
            np.concatenate([v, np.broadcast_to(flat, v.shape[:2] + (1,))], axis=2),
            np.concatenate([w, np.broadcast_to(flat, w.shape[:2] + (1,))], axis=2))
        edge = real & (near <= bound[:, None]) & (enters & (best < bound))[:, None]
        vertex = (edge | np.roll(edge, 1, axis=1)) & self._reflex[zone]
        pair, t = _crossings(start, d, a[:, 2] - lo, hi - a[:, 2], v, ex, ey, edge, vertex,
                             enters & (best < bound), self._inward[zone],
                             (t0, t1, best, bound), (samples, sampled, np.sqrt((d * d).sum(1))))
        if len(pair):
            found = self._depth_at(a[pair], d[pair], zone[pair], t[:, None])[:, 0]
            np.maximum.at(best, pair, found)
        return np.where(enters, best, 0.0)

    def _depth_at(self, a, d, zone, t) -> np.ndarray:
        """Depths (P, S) of points a + t d at parameters ``t`` (P, S) of segments a->a+d."""
        n, k = t.shape
        points = (a[:, None] + t[..., None] * d[:, None]).reshape(-1, 3)
        return self.depth(points, np.repeat(zone, k)).reshape(n, k)

    def clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        n, k = len(a), len(self.counts)
        seg = np.repeat(np.arange(n), k)
        zone = np.tile(np.arange(k), n)
        return self.pair_clearance(a[seg], b[seg], zone).reshape(n, k)

    def footprint_gap(self, a, b) -> np.ndarray:
        """Plan-view distance (N, k) to the polygons; -1e-9 where a segment meets one."""
        n, k = len(a), len(self.counts)
        seg = np.repeat(np.arange(n), k)
        zone = np.tile(np.arange(k), n)
        out = np.empty(n * k)
        for part in _chunks(n * k, 4 * self.vertices.shape[1]):
            v, w, cen = self._edges(zone[part])
            out[part] = _segment_polygon_2d(a[seg[part], :2] - cen, b[seg[part], :2] - cen, v, w)
        return np.where(out > 0.0, out, -1e-9).reshape(n, k)

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        low = np.column_stack([self.vertices.min(axis=1), self.floors])
        high = np.column_stack([self.vertices.max(axis=1), self.ceilings])
        return low, high

    def sizes(self) -> np.ndarray:
        """The radius of a disc of the polygon's area: scales the swarm's depth penalty."""
        v, w = self._padded, self._next
        area = 0.5 * np.abs((v[..., 0] * w[..., 1] - w[..., 0] * v[..., 1]).sum(axis=1))
        return np.sqrt(area / np.pi)

    def outlines(self) -> list[np.ndarray]:
        return [self.vertices[i, :n] for i, n in enumerate(self.counts)]

    def limits(self) -> np.ndarray:
        return np.column_stack([self.floors, self.ceilings])

    def to_dicts(self) -> list[dict]:
        return [_limited({"shape": "prism", "polygon": self.vertices[i, :n].tolist()},
                         self.floors[i], self.ceilings[i])
                for i, n in enumerate(self.counts)]


def _limited(entry: dict, floor: float, ceiling: float) -> dict:
    entry["floor"] = float(floor)
    if math.isfinite(ceiling):
        entry["ceiling"] = float(ceiling)
    return entry
