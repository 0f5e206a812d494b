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
* **Vertex count**: a piece of more than :data:`MAX_FILE_VERTICES` vertices is
  simplified outward only: buffered by ``t``, simplified by ``t / 2`` and kept when it
  covers the piece (``t`` doubles from 0.25 m until it fits), so it grows by < 1.5 ``t``.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.ops import orient, split

MAX_FILE_VERTICES = 128  # per prism made from a zone file polygon
_FIRST_TOLERANCE = 0.25  # m


def simple_pieces(shell: np.ndarray, holes: list[np.ndarray], clip: shapely.Polygon | None
                  ) -> tuple[list[np.ndarray], list[str], float]:
    """The simple polygons ((n, 2) counter-clockwise, not closed) covering ``shell``
    minus ``holes`` (local m) within ``clip``; repair warnings; the largest outward
    growth (m) of a simplification (0 when none was needed)."""
    warnings: list[str] = []
    polygon = shapely.Polygon(shell, holes)
    if not shapely.is_valid(polygon):
        reason = shapely.is_valid_reason(polygon)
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
    pieces: list[np.ndarray] = []
    growth = 0.0
    for part in _simple(polygon):
        part, grown = _fitted(part)
        growth = max(growth, grown)
        ring = orient(part, 1.0).exterior.coords
        pieces.append(np.asarray(ring)[:-1])
    return pieces, warnings, growth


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


def _fitted(polygon: shapely.Polygon) -> tuple[shapely.Polygon, float]:
    """``polygon``, or with more than :data:`MAX_FILE_VERTICES` vertices an outward
    simplification of it that covers it; and how far (m) it may have grown."""
    if len(polygon.exterior.coords) - 1 <= MAX_FILE_VERTICES:
        return polygon, 0.0
    tolerance = _FIRST_TOLERANCE
    while True:
        grown = polygon.buffer(tolerance, quad_segs=2).simplify(tolerance / 2)
        grown = shapely.Polygon(grown.exterior)  # a buffer has no holes it did not fill
        if (len(grown.exterior.coords) - 1 <= MAX_FILE_VERTICES and grown.is_valid
                and grown.covers(polygon)):
            return grown, 1.5 * tolerance
        tolerance *= 2.0
