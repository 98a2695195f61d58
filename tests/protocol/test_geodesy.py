"""Flat-earth conversions against the paper's Table 2 and against the exact WGS-84 plane."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from protocol.geodesy import (
    body_to_ned,
    ecef_to_geodetic,
    flat_earth_offset,
    flat_earth_point,
    geodetic_to_ecef,
    local_offset,
    local_point,
    ltp_offset,
    ltp_point,
    ned_to_body,
)

# REFERENCE.md, Table 2: bucket, computed lon, lat, measured lon, lat, x (north), y (east).
TABLE_2_TEXT = """
1 118.814568333333 32.0355716666667 118.814568333252 32.0355717000009 -0.003710 7.64396e-6
2 118.814566666667 32.0355616666667 118.814566666580 32.0355616999963 -0.003710 8.20988e-6
3 118.814565000000 32.0355500000000 118.814564999898 32.0355500333329 -0.003710 9.62602e-6
4 118.814562800000 32.0355383333333 118.814561666554 32.0355383666608 -0.003710 0.106960664
5 118.814631983333 32.0355640916667 118.814631666581 32.0355633666638 0.080707 0.029891142
6 118.814630355967 32.0355533071667 118.814629999907 32.0355533666677 -0.006620 0.033600549
7 118.814628333333 32.0355423333334 118.814628333227 32.0355420333292 0.033396 1.00029e-5
8 118.814626500000 32.0355320333334 118.814626666549 32.0355316999997 0.037107 -0.015716843
"""
TABLE_2 = [tuple(float(v) for v in line.split()) for line in TABLE_2_TEXT.strip().splitlines()]
HOME = (32.0355, 118.8145)


@pytest.mark.parametrize("row", TABLE_2, ids=lambda r: f"bucket{int(r[0])}")
def test_table_2(row: tuple[float, ...]) -> None:
    _, clon, clat, mlon, mlat, x, y = row
    north, east = flat_earth_offset(mlat, mlon, clat, clon)
    assert abs(north - x) < 1e-5 and abs(east - y) < 1e-5


def test_table_2_bucket_6_is_printed_4um_off() -> None:
    _, clon, clat, mlon, mlat, x, _ = TABLE_2[5]
    assert 3e-6 < abs(flat_earth_offset(mlat, mlon, clat, clon)[0] - x) < 5e-6


@given(st.floats(-80, 80), st.floats(-300, 300), st.floats(-300, 300))
def test_inverses(lat0: float, north: float, east: float) -> None:
    for to_point, to_offset in [(flat_earth_point, flat_earth_offset), (local_point, local_offset)]:
        lat, lon = to_point(lat0, 10.0, north, east)
        n, e = to_offset(lat0, 10.0, lat, lon)
        assert abs(n - north) < 1e-6 and abs(e - east) < 1e-6


@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(-720, 720))
def test_body_rotation(forward: float, right: float, heading: float) -> None:
    n, e = body_to_ned(forward, right, heading)
    assert math.isclose(math.hypot(n, e), math.hypot(forward, right), abs_tol=1e-9)
    f, r = ned_to_body(n, e, heading)
    assert abs(f - forward) < 1e-9 and abs(r - right) < 1e-9


def test_body_axes() -> None:
    assert body_to_ned(1.0, 0.0, 90.0) == pytest.approx((0.0, 1.0), abs=1e-12)  # forward is east
    assert body_to_ned(0.0, 1.0, 90.0) == pytest.approx((-1.0, 0.0), abs=1e-12)  # right is south
    assert body_to_ned(0.0, 1.0, 0.0) == pytest.approx((0.0, 1.0), abs=1e-12)


@given(st.floats(-89, 89), st.floats(-180, 180), st.floats(-100, 9000))
def test_ecef_round_trip(lat: float, lon: float, alt: float) -> None:
    back = ecef_to_geodetic(*geodetic_to_ecef(lat, lon, alt))
    assert abs(back[0] - lat) < 1e-9 and abs(back[2] - alt) < 1e-5
    assert abs((back[1] - lon + 180) % 360 - 180) < 1e-9


def test_ltp_inverse() -> None:
    lat, lon, alt = ltp_point(*HOME, 12.0, -7.0, 1.5)
    n, e, u = ltp_offset(*HOME, lat, lon, 0.0, alt)
    assert (n, e, u) == pytest.approx((12.0, -7.0, 1.5), abs=1e-6)


def worst_error_m(to_point: object, distance_m: float) -> float:
    worst = 0.0
    for bearing in range(0, 360, 5):
        north = distance_m * math.cos(math.radians(bearing))
        east = distance_m * math.sin(math.radians(bearing))
        lat, lon = to_point(*HOME, north, east)  # type: ignore[operator]
        n, e, _ = ltp_offset(*HOME, lat, lon)
        worst = max(worst, math.hypot(n - north, e - east))
    return worst


def test_against_wgs84() -> None:
    """Equations 5-6 (sphere of the equatorial radius) against 1-4 (the ellipsoid's radii)."""
    assert 0.05 < worst_error_m(flat_earth_point, 15.0) < 0.07  # 5.8 cm at 15 m
    assert 1.1 < worst_error_m(flat_earth_point, 300.0) < 1.2
    assert worst_error_m(local_point, 15.0) < 2e-4  # 0.09 mm
    assert worst_error_m(local_point, 300.0) < 6e-3  # 4.6 mm
