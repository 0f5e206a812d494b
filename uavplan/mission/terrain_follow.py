"""How far below (or above) its terrain-frame legs ArduPilot Copter flies on a slope.

With ``MAV_FRAME_GLOBAL_TERRAIN_ALT`` waypoints Copter follows its own terrain database:
its height target is the ground under it plus the waypoints' height above ground, and it
follows that target with a lag. Measured on ArduPilot SITL up the Zürichberg
(``tests/test_sitl_terrain.py``'s slope, ground 535 -> 602 m, 0.245 at its steepest
sustained stretch; scripts-free: one flight per speed, lag = the target minus the
flown altitude): 1.60 m at 5 m/s, 3.66 m at 8 m/s, 5.78 m at 12 m/s (10.3 m/s flown
there). The vehicle climbed at 0.9, 1.3 and 1.7 m/s at most, never at
``WPNAV_SPEED_UP`` (2.5 m/s): it is the shaping of the terrain target, not the climb
limit, that lags. An acceleration-limited follower fits the three flights: the ground
climbs at ``r = speed * slope`` m/s and the lag is ``r² / (2 a)`` with ``a`` 0.47, 0.52
and 0.54 m/s²; :data:`FOLLOW_ACCEL` is below all three, so the predicted lag is above
every measured one. Descending slopes are taken to lag the same way (above the legs:
max_agl). Measured down the same slope at 10 m/s, planned with a 10.5 m lag over a 0.31
slope: Copter slowed to 4.0-6.6 m/s over the steepest stretch, and the track stayed
within 7.40 m of its legs (0.40 m horizontally).
"""

from __future__ import annotations

import math

import numpy as np

FOLLOW_ACCEL = 0.45  # m/s²: the effective vertical acceleration of Copter's terrain following
DEFAULT_SPEED = 10.0  # m/s: ArduPilot Copter's WPNAV_SPEED default (1000 cm/s)
SAMPLE = 5.0  # m in plan view between the ground samples a slope is taken from


def follow_lag(speed: float, slope: float) -> float:
    """Metres the vehicle trails its terrain target flying at ``speed`` (m/s) over
    ground of ``slope`` (rise over run, >= 0)."""
    return (speed * slope) ** 2 / (2.0 * FOLLOW_ACCEL)


def steepest_slopes(points: np.ndarray, judged: np.ndarray, ground) -> tuple[float, float]:
    """The steepest climb and the steepest descent (rise over run, both >= 0) of the
    ground under the ``judged`` legs ((m - 1,) bool) of the route ``points`` ((m, 3)
    local ENU m), in the direction flown, from ``ground`` (local (n, 2) -> m AMSL,
    bilinear) sampled every :data:`SAMPLE` m."""
    climb = descent = 0.0
    for k in np.flatnonzero(judged):
        a, b = points[k, :2], points[k + 1, :2]
        run = float(np.hypot(*(b - a)))
        if run < SAMPLE:
            continue
        count = math.ceil(run / SAMPLE) + 1
        t = np.linspace(0.0, 1.0, count)[:, None]
        rise = np.diff(ground(a + t * (b - a))) / (run / (count - 1))
        rise = rise[np.isfinite(rise)]
        if len(rise):
            climb, descent = max(climb, float(rise.max())), max(descent, float(-rise.min()))
    return climb, descent
