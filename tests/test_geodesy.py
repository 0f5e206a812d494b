"""Local metres <-> geodetic against geographiclib and a textbook ECEF formula.

The local frame (uavplan.world.geodesy): x, y the ENU east/north of the point's foot at the
origin's altitude, z the altitude above the origin's."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

from uavplan.world.geodesy import geodetic2local, local2geodetic
from uavplan.world.scenario import Origin

ORIGINS = [Origin(47.397742, 8.545594, 488.0), Origin(-35.363261, 149.165230, 584.0),
           Origin(69.5, -20.0, 10.0)]
A, F = 6378137.0, 1 / 298.257223563  # WGS84
E2 = F * (2 - F)


def _ecef(lat, lon, h):
    """Textbook geodetic -> ECEF (m), independent of pymap3d."""
    lat, lon = np.radians(lat), np.radians(lon)
    n = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
    return np.array([(n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon),
                     (n * (1 - E2) + h) * np.sin(lat)])


def _textbook_enu(lat, lon, h, o: Origin):
    lat0, lon0 = math.radians(o.lat), math.radians(o.lon)
    d = _ecef(lat, lon, h) - _ecef(o.lat, o.lon, o.alt)
    east = np.array([-math.sin(lon0), math.cos(lon0), 0])
    north = np.array([-math.sin(lat0) * math.cos(lon0), -math.sin(lat0) * math.sin(lon0),
                      math.cos(lat0)])
    up = np.array([math.cos(lat0) * math.cos(lon0), math.cos(lat0) * math.sin(lon0),
                   math.sin(lat0)])
    return np.array([east @ d, north @ d, up @ d])


@pytest.mark.parametrize("origin", [Origin(o.lat, o.lon, 0.0) for o in ORIGINS])
def test_geodesic_endpoints_at_10_km_land_where_geographiclib_puts_them(origin):
    """A point 10 km along a geodesic on the ellipsoid: azimuth and distance to < 1 cm."""
    for azimuth in (0.0, 37.0, 90.0, 200.0, 315.0):
        g = Geodesic.WGS84.Direct(origin.lat, origin.lon, azimuth, 10_000.0)
        local = geodetic2local([[g["lat2"], g["lon2"], origin.alt]], origin)[0]
        horizontal = math.atan2(local[0], local[1])
        sideways = 10_000.0 * abs(math.remainder(horizontal - math.radians(azimuth), math.tau))
        assert sideways < 0.01
        # the plan view is shorter than the 10 km arc by s^3 / (6 R^2) ~ 4 mm
        assert abs(np.linalg.norm(local) - 10_000.0) < 0.01
        assert local[2] == 0.0  # the origin's level surface is z = 0, not the tangent plane


@pytest.mark.parametrize("origin", ORIGINS)
def test_local2geodetic_keeps_the_azimuth_geographiclib_measures(origin):
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-10_000, 10_000, (20, 2)), np.zeros(20)])
    geo = local2geodetic(points, origin)
    for p, (lat, lon, _) in zip(points, geo, strict=True):
        inv = Geodesic.WGS84.Inverse(origin.lat, origin.lon, lat, lon)
        turn = math.remainder(math.radians(inv["azi1"]) - math.atan2(p[0], p[1]), math.tau)
        assert abs(turn) * np.hypot(p[0], p[1]) < 0.01


@pytest.mark.parametrize("origin", ORIGINS)
@pytest.mark.parametrize("reach", [10_000.0, 100_000.0])
def test_agrees_with_textbook_ecef_enu_to_a_millimetre(origin, reach):
    rng = np.random.default_rng(5)
    points = rng.uniform([-reach, -reach, -50], [reach, reach, 500], (50, 3))
    geo = local2geodetic(points, origin)
    for p, (lat, lon, h) in zip(points, geo, strict=True):
        foot = _textbook_enu(lat, lon, origin.alt, origin)
        assert np.linalg.norm(foot[:2] - p[:2]) < 1e-3
        assert abs(h - origin.alt - p[2]) < 1e-6  # z is the altitude above the origin's


@pytest.mark.parametrize("distance", [5_000.0, 8_000.0, 40_000.0])
def test_a_level_leg_far_out_stays_at_its_altitude(distance):
    """z is height above the origin's level surface: a point at z = 72 m is 72 m above
    origin.alt wherever it is, not d^2/2R higher as on the tangent plane (5 m at 8 km)."""
    origin = ORIGINS[0]
    geo = local2geodetic([[distance, 0.0, 72.0], [0.0, distance, 72.0]], origin)
    assert np.abs(geo[:, 2] - (origin.alt + 72.0)).max() < 1e-9
    for point in geo:  # the tangent plane's up is d^2/2R lower: 5.0 m at 8 km
        drop = 72.0 - _textbook_enu(*point, origin)[2]
        assert drop == pytest.approx(distance**2 / (2 * 6.38e6), rel=0.01)


@pytest.mark.parametrize("origin", ORIGINS)
@pytest.mark.parametrize("reach", [10_000.0, 500_000.0])
def test_round_trip_is_exact_to_a_micrometre(origin, reach):
    rng = np.random.default_rng(7)
    points = rng.uniform([-reach, -reach, 0], [reach, reach, 120], (200, 3))
    back = geodetic2local(local2geodetic(points, origin), origin)
    assert np.abs(back - points).max() < 1e-6


def test_origin_maps_to_origin_and_single_points_are_accepted():
    o = ORIGINS[0]
    assert np.allclose(local2geodetic([0, 0, 0], o), [[o.lat, o.lon, o.alt]], atol=1e-12)
    assert geodetic2local([o.lat, o.lon, o.alt], o).shape == (1, 3)
