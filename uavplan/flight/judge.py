"""Judge a flown track against a scenario's airspace: clearance, zone entries, bounds.

The track is the polyline through the logged positions in the scenario's local
ENU frame (metres, :mod:`uavplan.world.geodesy`), time linear along each segment.
Altitude (``altitude``):

- ``"amsl"`` (default): the log's AMSL altitude, so local z = altitude − ``origin.alt``
  (exactly, at any distance: :mod:`uavplan.world.geodesy`). Right when the autopilot's
  AMSL agrees with the scenario's origin, e.g. ArduPilot SITL started with
  ``--home ...,ALT,...`` or PX4 SITL at its home altitude; a real vehicle's GPS/baro
  altitude may be off by metres.
- ``"relative"``: the log's altitude above home plus ``home_alt`` (the mission's
  planned home altitude, else ``origin.alt``): right when the vehicle armed on the
  ground at the planned home.

Glitches first (:mod:`uavplan.flight.glitches`): a sample that jumps farther than
any vehicle flies and back again (or a position the reader found impossible) is not
judged and is reported with its time; a jump the following samples agree with cuts
the track into pieces judged one by one.

Only the airborne part of each piece is judged: from the last sample before the
first one more than :data:`AIRBORNE_HEIGHT` above the start ground to the first
sample after the last such one, so no airborne stretch between samples is left out.
Height above the start ground is the log's relative altitude (above home, which
autopilots set where they arm) and, with ``altitude="amsl"``, also the judged AMSL
altitude minus the piece's first sample's: airborne when either says so, so the
altitude judged always decides too. A flight whose last sample is more than
:data:`GROUND_TOLERANCE` above its start ground in the judged altitude (under amsl,
above the last piece's first sample) did not land in the log: what was flown after
it cannot be verified, a problem. One whose first sample is that far above home
(relative altitude) gets a note: it may have taken off before the log.

In that window:

- every zone's minimum clearance (distance to its surface, negative inside) is exact
  along the polyline, with its time and position;
- every zone entry (clearance < 0) has the times the track goes in and out, found by
  bisection on the same distance;
- time outside the bounds box is exact along the polyline; a planar scenario's box
  has no height and is judged in x and y only.
- ground noise: GPS and baro altitudes of a vehicle on the ground scatter by a metre
  or two. One tolerance, :data:`GROUND_TOLERANCE`, holds for every floor at or below
  the ground (z <= 0): the bounds box's and each cylinder's and prism's are taken
  that much lower, so a vehicle standing in a ground-floored zone's footprint is
  inside it whatever its altitude noise.
- samples on the ground (outside the judged window) inside a zone are reported apart,
  as "on the ground inside" the zone with their times, not as entries.
- with a planned route (:func:`uavplan.mission.safety.flown_route`), the largest
  horizontal and 3D distance of the track from it, evaluated every
  :data:`DEVIATION_STEP` along the track (distance is 1-Lipschitz, so within half a
  step of the exact maximum).

All zone geometry goes through :func:`zone_clearance`, one call to the package's
segment-sphere distance.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..core.errors import InputError
from ..mission.safety import CLEARANCE_SLACK
from ..world.geodesy import geodetic2local
from ..world.scenario import Scenario, zone_label
from ..world.spheres import segment_squared_distances
from ..world.zones import Zones
from .glitches import Glitch, Step, clean
from .logs import Track

ALTITUDES = ("amsl", "relative")
AIRBORNE_HEIGHT = 0.5  # m above the start ground: lower samples are on the ground
GROUND_TOLERANCE = 2.0  # m: altitude noise on the ground; floors at z <= 0 reach this far down
DEVIATION_STEP = 0.2  # m: track spacing at which the route deviation is evaluated
_CHUNK = 1_000_000  # (segment, zone) pairs per distance call
_REFINE = 16  # sub-segments per refinement round of the closest point
_REFINE_ROUNDS = 7  # 16^-7: the closest point to 4e-9 of its segment
_BISECTIONS = 40  # zone crossings to 1e-12 of their segment


@dataclass(frozen=True)
class ZoneClearance:
    """The track's closest approach to one zone: m, s since boot, local ENU m."""

    zone: int
    clearance: float  # to the zone's surface; negative inside
    time: float
    position: np.ndarray  # (3,)


@dataclass(frozen=True)
class ZoneEntry:
    """One stretch of the track inside a zone."""

    zone: int
    time_in: float  # s
    time_out: float  # s
    clearance: float  # m, the deepest point (negative)
    still_inside: bool  # the airborne part ends inside the zone
    already_inside: bool  # the airborne part starts inside the zone


@dataclass(frozen=True)
class BoundsExcursion:
    """One stretch of the track outside the bounds box."""

    time_out: float  # s
    time_back: float  # s
    distance: float  # m, farthest logged position from the box
    time: float  # s, when it was there
    position: np.ndarray  # (3,) local ENU m


@dataclass(frozen=True)
class GroundStay:
    """Samples standing (outside the judged window) inside a zone's footprint."""

    zone: int
    time_in: float  # s, first such sample
    time_out: float  # s, last such sample
    samples: int


@dataclass(frozen=True)
class Deviation:
    """Largest distance of the track from the planned route: m, s since boot."""

    horizontal: float
    horizontal_time: float
    distance: float  # 3D
    time: float


@dataclass(frozen=True, eq=False)
class FlightReport:
    """The verdict on a flown track against one scenario."""

    track: Track
    altitude: str  # "amsl" or "relative"
    home_alt: float  # m AMSL the relative altitude is added to ("relative" only)
    points: np.ndarray  # (N, 3) the whole track, local ENU m
    airborne: np.ndarray | None  # indices of the judged samples; None: the vehicle never flew
    length: float  # m flown in the judged window
    zones: list[ZoneClearance]
    entries: list[ZoneEntry]
    excursions: list[BoundsExcursion]
    time_outside: float  # s outside the bounds
    required: float  # the scenario's clearance, m
    deviation: Deviation | None = None
    notes: list[str] = field(default_factory=list)
    zone_names: tuple[str | None, ...] = ()  # the scenario's, for messages (zone_label)
    glitches: list[Glitch] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    ground: list[GroundStay] = field(default_factory=list)
    unverified: list[tuple[float, str]] = field(default_factory=list)  # (time s, why)

    def zone_label(self, i: int) -> str:
        """``nfz[i]``, or ``nfz[i] "name"`` for a named zone."""
        return zone_label(i, self.zone_names)

    @property
    def times(self) -> tuple[float, float] | None:
        """First and last time (s) of the judged window."""
        if self.airborne is None:
            return None
        window = self.track.time[self.airborne]
        return float(window[0]), float(window[-1])

    @property
    def nearest(self) -> ZoneClearance | None:
        return min(self.zones, key=lambda z: z.clearance) if self.zones else None

    @property
    def shortfalls(self) -> list[ZoneClearance]:
        """Zones passed closer than required but not entered."""
        entered = {e.zone for e in self.entries}
        return [z for z in self.zones if z.zone not in entered
                and z.clearance < self.required - CLEARANCE_SLACK]

    @property
    def safe(self) -> bool:
        return not self.problems()

    def problems(self) -> list[str]:
        """One line per entry, shortfall and bounds excursion, in time order."""
        found: list[tuple[float, str]] = []
        for e in self.entries:
            start = "is inside" if e.already_inside else "enters"
            end = ("is still inside at the end of the flight" if e.still_inside
                   else f"leaves at t={e.time_out:.1f} s")
            found.append((e.time_in, f"track {start} {self.zone_label(e.zone)}"
                                     f" at t={e.time_in:.1f} s (clearance {e.clearance:.2f} m)"
                                     f" and {end}"))
        for z in self.shortfalls:
            found.append((z.time, f"track passes {self.zone_label(z.zone)} at t={z.time:.1f} s"
                                  f" (clearance {z.clearance:.2f} m, {self.required:g} m"
                                  " required)"))
        found += self.unverified
        for x in self.excursions:
            found.append((x.time_out, f"track leaves the bounds at t={x.time_out:.1f} s and"
                                      f" is back at t={x.time_back:.1f} s ({x.distance:.2f} m"
                                      f" outside at t={x.time:.1f} s, {_fmt(x.position)})"))
        return [text for _, text in sorted(found, key=lambda f: f[0])]


def zone_clearance(a: np.ndarray, b: np.ndarray, scenario: Scenario,
                   zones: np.ndarray | None = None) -> np.ndarray:
    """Clearance (K, n), m, of segments a->b (K, 3 each) to the zones' surfaces.

    The exact minimum over each segment, negative inside; ``zones`` picks the zones
    (default all). A segment with ``a == b`` is a point. The one place zone geometry
    enters this module.
    """
    model = scenario.zones
    if zones is not None:
        keep = np.zeros(model.count, bool)
        keep[zones] = True
        model = model.take(keep)
        order = np.argsort(np.argsort(zones))  # zones may come in any order
    out = np.empty((len(a), model.count))
    rows = max(1, _CHUNK // max(1, model.count))
    for i in range(0, len(a), rows):
        out[i:i + rows] = model.clearance(a[i:i + rows], b[i:i + rows])
    return out if zones is None else out[:, order]


def local_track(track: Track, scenario: Scenario, altitude: str = "amsl",
                home_alt: float | None = None) -> np.ndarray:
    """The track's positions (N, 3) in the scenario's local ENU frame, m (module docstring)."""
    if altitude not in ALTITUDES:
        raise InputError(f"unknown altitude reference {altitude!r} (use amsl or relative)")
    if altitude == "amsl":
        alt = track.alt
    else:
        if np.isnan(track.relative_alt).any():
            raise InputError(f"{track.source}: the log does not give a relative altitude for"
                             f" every sample: use --altitude amsl")
        alt = track.relative_alt + (scenario.origin.alt if home_alt is None else home_alt)
    return geodetic2local(np.column_stack([track.lat, track.lon, alt]), scenario.origin)


def start_height(track: Track, points: np.ndarray, piece: np.ndarray,
                 altitude: str = "amsl") -> np.ndarray:
    """Height (n,), m, of the samples ``piece`` above the start ground (module docstring):
    relative altitude and, under amsl, the local z above the piece's first sample's."""
    relative = track.relative_alt[piece]
    if altitude != "amsl":
        return relative
    return np.fmax(relative, points[piece, 2] - points[piece[0], 2])


def airborne_window(height: np.ndarray) -> slice | None:
    """The samples judged (module docstring) of heights ``height``, or None."""
    up = np.nonzero(height > AIRBORNE_HEIGHT)[0]
    if not len(up):
        return None
    return slice(max(int(up[0]) - 1, 0), min(int(up[-1]) + 2, len(height)))


def ground_floored(scenario: Scenario) -> Scenario:
    """``scenario`` with every cylinder and prism floor at z <= 0 lowered to
    -:data:`GROUND_TOLERANCE` (module docstring)."""
    shapes = [shape if shape.kind == "sphere" else replace(
        shape, floors=np.where(shape.floors <= 0, np.minimum(shape.floors, -GROUND_TOLERANCE),
                               shape.floors))
              for shape in scenario.zones.shapes]
    return replace(scenario, zones=Zones(*shapes))


def check_track(track: Track, scenario: Scenario, altitude: str = "amsl",
                home_alt: float | None = None, route: np.ndarray | None = None) -> FlightReport:
    """Judge ``track`` against ``scenario`` (and, given, the planned ``route`` (m, 3) local m)."""
    home = scenario.origin.alt if home_alt is None else home_alt
    points = local_track(track, scenario, altitude, home)
    t = track.time
    cleaned = clean(points, t)
    glitches = [Glitch(time, 1, float("nan")) for time, _, _ in track.impossible]
    glitches += cleaned.glitches
    if altitude == "amsl":  # relative altitude's own glitches would fake a take-off
        relative = clean(np.nan_to_num(track.relative_alt, nan=0.0)[:, None], t,
                         "relative altitude")
        pieces = [p[relative.keep[p]] for p in cleaned.pieces]
        cleaned = replace(cleaned, keep=cleaned.keep & relative.keep,
                          pieces=[p for p in pieces if len(p)])
        glitches += relative.glitches
    glitches.sort(key=lambda g: g.time)
    judged_scenario = ground_floored(scenario)
    windows, heights = [], []
    for piece in cleaned.pieces:
        height = start_height(track, points, piece, altitude)
        heights.append(height)
        window = airborne_window(height)
        if window is not None:
            windows.append(piece[window])
    unverified, start_notes = _unverified(track, points, cleaned.pieces, altitude,
                                          _ground_rise(scenario, points, cleaned.pieces))
    ground = _ground(points, t, cleaned.keep, windows, judged_scenario)
    notes = [*track.notes, *start_notes]
    report = dict(glitches=glitches, steps=cleaned.steps, ground=ground,
                  unverified=unverified)
    if not windows:
        height = max(float(np.nanmax(h)) for h in heights)
        notes.append(f"the vehicle never rose more than {AIRBORNE_HEIGHT:g} m above its start"
                     f" (largest height {height:.2f} m): nothing was flown to check")
        return FlightReport(track, altitude, home, points, None, 0.0, [], [], [], 0.0,
                            scenario.clearance, None, notes, scenario.zone_names, **report)
    zones: dict[int, ZoneClearance] = {}
    entries, excursions, outside, length = [], [], 0.0, 0.0
    for window in windows:
        p, tw = points[window], t[window]
        if len(p) == 1:  # one airborne sample: a zero-length segment
            p, tw = np.repeat(p, 2, axis=0), np.repeat(tw, 2)
        length += float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        closest, found = _zones(p, tw, judged_scenario)
        for z in closest:
            if z.zone not in zones or z.clearance < zones[z.zone].clearance:
                zones[z.zone] = z
        entries += found
        out, time_out, bounds_note = _bounds(p, tw, scenario)
        excursions += out
        outside += time_out
    if bounds_note:
        notes.append(bounds_note)
    deviation = None
    if route is not None:  # each window on its own: no segment across a step
        parts = [_deviation(points[w], t[w], route) for w in windows]
        flat = max(parts, key=lambda d: d.horizontal)
        full = max(parts, key=lambda d: d.distance)
        deviation = Deviation(flat.horizontal, flat.horizontal_time, full.distance, full.time)
    return FlightReport(track, altitude, home, points, np.concatenate(windows), length,
                        [zones[k] for k in sorted(zones)],
                        sorted(entries, key=lambda e: e.time_in), excursions, outside,
                        scenario.clearance, deviation, notes, scenario.zone_names, **report)


def _ground_rise(scenario: Scenario, points: np.ndarray, pieces: list[np.ndarray]) -> float:
    """How much higher (m) the DEM ground is under the log's last sample than under its
    last piece's first (0 without terrain, or over unknown ground): a flight over
    terrain may land on higher ground than it took off from."""
    if scenario.terrain is None:
        return 0.0
    last = pieces[-1]
    ground = scenario.terrain.model.ground(points[[last[0], last[-1]], :2])
    rise = float(ground[1] - ground[0])
    return rise if np.isfinite(rise) else 0.0


def _unverified(track: Track, points: np.ndarray, pieces: list[np.ndarray],
                altitude: str, rise: float = 0.0) -> tuple[list[tuple[float, str]], list[str]]:
    """Problems (time, text) of a log that ends in the air (``rise``: m the ground under
    its end is above the take-off ground), and notes of one that may start there (module
    docstring)."""
    found, notes = [], []
    last = pieces[-1]
    if altitude == "amsl":
        end = float(points[last[-1], 2] - points[last[0], 2]) - rise
    else:
        end = float(track.relative_alt[last[-1]]) - rise
    if end > GROUND_TOLERANCE:
        time = float(track.time[last[-1]])
        found.append((time, f"the log ends {end:.1f} m above the take-off ground at t={time:.1f}"
                            " s: the vehicle had not landed; what it flew after the log"
                            " cannot be verified"))
    start = float(track.relative_alt[pieces[0][0]])
    if start > GROUND_TOLERANCE:
        notes.append(f"the log starts {start:.1f} m above home (relative altitude) at"
                     f" t={track.time[pieces[0][0]]:.1f} s: if the vehicle was flying, what it"
                     " flew before the log is not judged")
    return found, notes


def _ground(points: np.ndarray, t: np.ndarray, keep: np.ndarray, windows: list,
            scenario: Scenario) -> list[GroundStay]:
    """Runs of kept samples outside every judged window that are inside a zone."""
    if scenario.nfz_count == 0:
        return []
    standing = keep.copy()
    for window in windows:
        standing[window[0]:window[-1] + 1] = False
    idx = np.flatnonzero(standing)
    if not len(idx):
        return []
    inside = zone_clearance(points[idx], points[idx], scenario) < 0  # (n, zones)
    stays = []
    for zone in np.flatnonzero(inside.any(axis=0)):
        mask = np.zeros(len(points), bool)
        mask[idx[inside[:, zone]]] = True
        for first, last in _runs(mask):
            stays.append(GroundStay(int(zone), float(t[first]), float(t[last]),
                                    int(mask[first:last + 1].sum())))
    return sorted(stays, key=lambda g: g.time_in)


def _zones(p: np.ndarray, t: np.ndarray,
           scenario: Scenario) -> tuple[list[ZoneClearance], list[ZoneEntry]]:
    """Closest approach to and entries into every zone along the polyline ``p`` at times ``t``."""
    if scenario.nfz_count == 0:
        return [], []
    a, b = p[:-1], p[1:]
    closest = []
    entries: list[ZoneEntry] = []
    block = max(1, _CHUNK // len(p))  # zones per block: (N, block) arrays at most
    for first in range(0, scenario.nfz_count, block):
        zones = np.arange(first, min(first + block, scenario.nfz_count))
        seg = zone_clearance(a, b, scenario, zones)  # (N - 1, block)
        inside = zone_clearance(p, p, scenario, zones) < 0  # (N, block)
        for j, zone in enumerate(zones):
            k = int(np.argmin(seg[:, j]))
            s = _closest(a[k], b[k], scenario, int(zone))
            closest.append(ZoneClearance(int(zone), float(seg[k, j]), _at(t, k, s),
                                         a[k] + s * (b[k] - a[k])))
            entries += _entries(a, b, t, seg[:, j], inside[:, j], scenario, int(zone))
    return closest, sorted(entries, key=lambda e: e.time_in)


def _entries(a: np.ndarray, b: np.ndarray, t: np.ndarray, seg: np.ndarray,
             inside: np.ndarray, scenario: Scenario, zone: int) -> list[ZoneEntry]:
    """The stretches inside ``zone``: runs of segments with clearance < 0, in and out times."""
    ks = np.nonzero(seg < 0)[0]
    if not len(ks):
        return []
    s_in = np.zeros(len(ks))
    s_out = np.ones(len(ks))
    enter = ~inside[ks] & inside[ks + 1]  # crossing in: outside at a, inside at b
    leave = inside[ks] & ~inside[ks + 1]
    s_in[enter] = _crossing(a[ks[enter]], b[ks[enter]], scenario, zone)
    s_out[leave] = _crossing(a[ks[leave]], b[ks[leave]], scenario, zone)
    for j in np.nonzero(~inside[ks] & ~inside[ks + 1])[0]:  # in and out between two samples
        k = ks[j]
        mid = _closest(a[k], b[k], scenario, zone)
        p_mid = a[k] + mid * (b[k] - a[k])
        s_in[j] = mid * _crossing(a[k:k + 1], p_mid[None], scenario, zone)[0]
        s_out[j] = mid + (1 - mid) * _crossing(p_mid[None], b[k:k + 1], scenario, zone)[0]
    found: list[ZoneEntry] = []
    for j, k in enumerate(ks):
        depth = float(seg[k])
        if found and inside[k] and k > 0 and ks[j - 1] == k - 1:
            last = found[-1]
            found[-1] = ZoneEntry(zone, last.time_in, _at(t, k, s_out[j]),
                                  min(last.clearance, depth), bool(inside[k + 1]) and
                                  k + 2 == len(t), last.already_inside)
            continue
        found.append(ZoneEntry(zone, _at(t, k, s_in[j]), _at(t, k, s_out[j]), depth,
                               bool(inside[k + 1]) and k + 2 == len(t),
                               bool(inside[k]) and k == 0))
    return found


def _crossing(a: np.ndarray, b: np.ndarray, scenario: Scenario, zone: int) -> np.ndarray:
    """Where (K,) in [0, 1] segments a->b cross ``zone``'s surface; one end in, one out."""
    if not len(a):
        return np.zeros(0)
    zones = np.array([zone])

    def inside(s: np.ndarray) -> np.ndarray:
        q = a + s[:, None] * (b - a)
        return zone_clearance(q, q, scenario, zones)[:, 0] < 0

    lo, hi = np.zeros(len(a)), np.ones(len(a))
    start_in = inside(lo)
    for _ in range(_BISECTIONS):
        mid = (lo + hi) / 2
        same = inside(mid) == start_in
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return (lo + hi) / 2


def _closest(a: np.ndarray, b: np.ndarray, scenario: Scenario, zone: int) -> float:
    """Where in [0, 1] segment a->b comes closest to ``zone``, by refining sub-segments.

    Each round splits the interval into :data:`_REFINE` sub-segments and keeps the
    one whose exact clearance is least: the closest point is in it.
    """
    zones = np.array([zone])
    lo, hi = 0.0, 1.0
    for _ in range(_REFINE_ROUNDS):
        s = np.linspace(lo, hi, _REFINE + 1)
        q = a + s[:, None] * (b - a)
        j = int(np.argmin(zone_clearance(q[:-1], q[1:], scenario, zones)[:, 0]))
        lo, hi = float(s[j]), float(s[j + 1])
    return (lo + hi) / 2


def _bounds(p: np.ndarray, t: np.ndarray,
            scenario: Scenario) -> tuple[list[BoundsExcursion], float, str | None]:
    """Stretches outside the bounds box, the time (s) outside in all, and a note."""
    low, high = scenario.bounds_min.astype(float), scenario.bounds_max.astype(float)
    note = None
    if scenario.planar:
        low[2], high[2] = -np.inf, np.inf
        note = "planar scenario: the bounds are judged in x and y only"
    elif low[2] <= 0:
        low[2] = min(low[2], -GROUND_TOLERANCE)
    a, b = p[:-1], p[1:]
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (low - a) / d, (high - a) / d
    flat = d == 0
    within = (a >= low) & (a <= high)
    enter = np.where(flat, np.where(within, -np.inf, np.inf), np.minimum(t0, t1))
    exit_ = np.where(flat, np.where(within, np.inf, -np.inf), np.maximum(t0, t1))
    s0 = np.maximum(enter.max(axis=1), 0.0)
    s1 = np.minimum(exit_.min(axis=1), 1.0)
    inside_part = np.clip(s1 - s0, 0.0, 1.0)
    dt = np.diff(t)
    outside_time = float(((1.0 - inside_part) * dt).sum())
    gap = np.linalg.norm(np.maximum(np.maximum(low - p, p - high), 0.0), axis=1)
    out = gap > 0
    excursions = []
    for first, last in _runs(out):
        time_out = t[0] if first == 0 else _at(t, first - 1, s1[first - 1])
        time_back = t[-1] if last == len(p) - 1 else _at(t, last, s0[last])
        worst = first + int(np.argmax(gap[first:last + 1]))
        excursions.append(BoundsExcursion(float(time_out), float(time_back), float(gap[worst]),
                                          float(t[worst]), p[worst].copy()))
    return excursions, outside_time, note


def _deviation(p: np.ndarray, t: np.ndarray, route: np.ndarray) -> Deviation:
    """Largest horizontal and 3D distance of the polyline ``p`` from the polyline ``route``."""
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    pieces = np.maximum(np.ceil(steps / DEVIATION_STEP).astype(int), 1)
    k = np.repeat(np.arange(len(steps)), pieces)
    s = (np.arange(len(k)) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / pieces[k]
    dense = np.vstack([p[k] + s[:, None] * (p[k + 1] - p[k]), p[-1:]])
    dense_t = np.concatenate([t[k] + s * (t[k + 1] - t[k]), t[-1:]])
    a, b = route[:-1], route[1:]
    if len(a) == 0:
        a = b = route[:1]
    flat = np.array([1.0, 1.0, 0.0])
    horizontal = np.empty(len(dense))
    full = np.empty(len(dense))
    rows = max(1, _CHUNK // len(a))
    for i in range(0, len(dense), rows):
        chunk = dense[i:i + rows]
        full[i:i + rows] = segment_squared_distances(a, b, chunk).min(axis=0)
        horizontal[i:i + rows] = segment_squared_distances(a * flat, b * flat,
                                                           chunk * flat).min(axis=0)
    jh, j3 = int(np.argmax(horizontal)), int(np.argmax(full))
    return Deviation(float(np.sqrt(horizontal[jh])), float(dense_t[jh]),
                     float(np.sqrt(full[j3])), float(dense_t[j3]))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1, strict=True))


def _at(t: np.ndarray, k: int, s: float) -> float:
    """Time (s) at fraction ``s`` of segment ``k``."""
    return float(t[k] + s * (t[k + 1] - t[k]))


def _fmt(p: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.2f}" for x in p) + "]"
