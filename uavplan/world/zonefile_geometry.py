"""A zone file's polygon (local ENU metres) -> simple polygons the planner's prisms take.

The planner's zones are prisms of simple polygons (no holes, no self-contact). A
published polygon becomes a list of them that together cover exactly the published
area — the outer ring minus its holes — within ``clip`` (the region where anything is
judged; a zone is not needed beyond it), or more, never less:

* **Validity** by GEOS (:func:`shapely.is_valid`). An invalid polygon is repaired only
  where the repair can make it larger: holes that break validity are dropped, and a
  self-intersecting outer ring becomes every region its line encloses (the union of the
  faces of the noded ring), never one winding rule's smaller reading. Each repair is a
  warning.
* **Holes** are cut out: the polygon is split along vertical lines through its holes
  until no piece has one, so a path may still pass through a hole.
* **Vertex count**: a piece of more than :data:`MAX_FILE_VERTICES` vertices is cut
  in two along a line through its median vertex, again until every piece fits: any
  vertex count, and nothing is simplified away (a prism's cost grows with its edges, and
  the scenario's simplicity test with their square).
"""

from __future__ import annotations

import re

import numpy as np
import shapely
from shapely.ops import orient, split

MAX_FILE_VERTICES = 128  # per prism made from a zone file polygon
_MAX_CUTS = 24  # halvings of a long ring: 2**24 x 128 vertices


def simple_pieces(shell: np.ndarray, holes: list[np.ndarray], clip: shapely.Polygon | None
                  ) -> tuple[list[np.ndarray], list[str]]:
    """The simple polygons ((n, 2) counter-clockwise, not closed) covering ``shell``
    minus ``holes`` (local m) within ``clip``, and repair warnings."""
    warnings: list[str] = []
    polygon = shapely.Polygon(shell, holes)
    if not shapely.is_valid(polygon):
        reason = _readable(shapely.is_valid_reason(polygon))
        outer = shapely.Polygon(shell)
        if holes and shapely.is_valid(outer):
            polygon = outer
            warnings.append(f"invalid holes ({reason}): dropped, the zone is its whole"
                            " outer ring")
        else:
            polygon = _enclosed(shell)
            warnings.append(f"invalid outer ring ({reason}): repaired to all it"
                            " encloses" + (
                                f", its {len(holes)} hole(s) dropped" if holes else ""))
    if clip is not None and not clip.covers(polygon):
        polygon = polygon.intersection(clip)
    pieces = [np.asarray(orient(piece, 1.0).exterior.coords)[:-1]
              for part in _simple(polygon) for piece in _fitted(part)]
    return pieces, warnings


def _readable(reason: str) -> str:
    """GEOS's validity reason with its point in local metres: ``Ring Self-intersection at
    x 395.5 m, y 33.0 m``."""
    return re.sub(r"\[\s*(\S+)\s+(\S+)\s*\]",
                  lambda m: f" at x {float(m[1]):.1f} m, y {float(m[2]):.1f} m", reason)


def _enclosed(shell: np.ndarray) -> shapely.Geometry:
    """Every region a (self-intersecting) ring encloses: the union of its line's faces."""
    line = shapely.LineString(np.vstack([shell, shell[:1]]))
    faces = shapely.polygonize([shapely.unary_union(line)])
    return shapely.unary_union(list(faces.geoms)) if len(faces.geoms) else shapely.Polygon()


def _simple(geometry: shapely.Geometry) -> list[shapely.Polygon]:
    """The polygons of ``geometry`` with their holes cut out, each simple, none empty."""
    out: list[shapely.Polygon] = []
    stack = [g for g in shapely.get_parts(geometry) if isinstance(g, shapely.Polygon)]
    while stack:
        polygon = stack.pop()
        if polygon.is_empty or polygon.area <= 0.0:
            continue
        if not polygon.interiors:
            out.append(polygon)
            continue
        x = shapely.Polygon(polygon.interiors[0]).representative_point().x
        _, low, _, high = polygon.bounds
        cut = shapely.LineString([(x, low - 1.0), (x, high + 1.0)])
        parts = split(polygon, cut)
        stack.extend(g for g in shapely.get_parts(parts) if isinstance(g, shapely.Polygon))
    return out


def _fitted(polygon: shapely.Polygon, depth: int = 0) -> list[shapely.Polygon]:
    """``polygon`` cut, while it has more than :data:`MAX_FILE_VERTICES` vertices, along
    lines through its median vertex (vertical, then horizontal, in turn) into pieces
    that together cover exactly it."""
    coords = np.asarray(polygon.exterior.coords)[:-1]
    if len(coords) <= MAX_FILE_VERTICES or depth >= _MAX_CUTS:
        return [polygon]
    axis = depth % 2
    at = float(np.median(coords[:, axis]))
    low, high = polygon.bounds[1 - axis] - 1.0, polygon.bounds[3 - axis] + 1.0
    cut = shapely.LineString([(at, low), (at, high)] if axis == 0 else [(low, at), (high, at)])
    parts = [g for g in shapely.get_parts(split(polygon, cut))
             if isinstance(g, shapely.Polygon) and g.area > 0.0]
    if len(parts) < 2:
        return [polygon]
    return [piece for part in parts for piece in _fitted(part, depth + 1)]
