"""Survey maths: marks to body offsets, offsets to points in motion, and the paper's scaling."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from protocol.geodesy import body_to_ned, flat_earth_point, ltp_offset, ltp_point
from protocol.survey import (
    Mark,
    body_offsets,
    mark_from_fixes,
    offsets_problems,
    paper_scaled_offset,
    points_from_offsets,
)

lats = st.floats(-70, 70)
lons = st.floats(-179, 179)
headings = st.floats(-180, 180)
within_15m = st.tuples(st.floats(0, 15), st.floats(0, 360)).map(
    lambda p: (p[0] * math.cos(math.radians(p[1])), p[0] * math.sin(math.radians(p[1])))
)
eight_offsets = st.lists(within_15m, min_size=8, max_size=8)


def true_point(lat: float, lon: float, heading: float, offset: tuple[float, float]) -> Mark:
    """Where a bucket point really is, on the WGS-84 ellipsoid."""
    north, east = body_to_ned(*offset, heading)
    plat, plon, _ = ltp_point(lat, lon, north, east)
    return Mark(plat, plon, 0.0, 1)


def ground_distance_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    n, e, _ = ltp_offset(a[0], a[1], b[0], b[1])
    return math.hypot(n, e)


@given(lats, lons, headings, eight_offsets)
def test_marks_give_the_offsets_back(
    lat: float, lon: float, heading0: float, offsets: list[tuple[float, float]]
) -> None:
    reference = Mark(lat, lon, 0.0, 1)
    marks = [true_point(lat, lon, heading0, o) for o in offsets]
    for (f, r), (gf, gr) in zip(offsets, body_offsets(reference, heading0, marks), strict=True):
        assert math.hypot(gf - f, gr - r) < 1e-3


@given(lats, lons, headings, headings, eight_offsets)
def test_points_in_motion_agree_with_wgs84(
    lat: float, lon: float, heading0: float, heading: float, offsets: list[tuple[float, float]]
) -> None:
    """The whole chain: survey at heading0, drive away and turn, compute the points."""
    reference = Mark(lat, lon, 0.0, 1)
    measured = body_offsets(
        reference, heading0, [true_point(lat, lon, heading0, o) for o in offsets]
    )
    ant_lat, ant_lon = flat_earth_point(lat, lon, 120.0, -80.0)
    got = points_from_offsets(ant_lat, ant_lon, heading, measured)
    for o, p in zip(offsets, got, strict=True):
        t = true_point(ant_lat, ant_lon, heading, o)
        assert ground_distance_m(p, (t.lat_deg, t.lon_deg)) < 0.01


def test_mark_from_fixes_mean_and_spread() -> None:
    lat, lon = 32.0355, 118.8145
    ring = [true_point(lat, lon, 0.0, (0.02 * math.cos(a), 0.02 * math.sin(a))) for a in range(6)]
    mark = mark_from_fixes([(m.lat_deg, m.lon_deg) for m in ring], alts=[10.0, 12.0])
    assert mark.n_fixes == 6 and mark.alt_m == 11.0
    assert ground_distance_m((mark.lat_deg, mark.lon_deg), (lat, lon)) < 0.01
    assert 0.015 < mark.spread_m < 0.025
    with pytest.raises(ValueError, match="at least one fix"):
        mark_from_fixes([])


def test_offsets_problems() -> None:
    good = [(6.0, -0.6), (6.0, 0.6), (7.2, -0.6), (7.2, 0.6)]
    good += [(-6.0, -0.6), (-6.0, 0.6), (-7.2, -0.6), (-7.2, 0.6)]
    assert offsets_problems(good) == []
    assert offsets_problems(good[:7]) == ["needs 8 offsets, got 7"]
    far = [*good[:7], (400.0, 0.0)]
    assert offsets_problems(far) == ["point 8: 394.0 m from point 1"]
    bad = [*good[:6], (math.nan, 0.0), (3e6, 0.0)]
    assert offsets_problems(bad) == [
        "point 7: offset not finite",
        "point 8: offset outside the SURVEY field",
    ]


# --- the paper's equations 7-8 --------------------------------------------------------------


def paper_error_m(offset: tuple[float, float], heading0: float, heading1: float) -> float:
    n0, e0 = body_to_ned(*offset, heading0)
    n1, e1 = body_to_ned(*offset, heading1)
    pn, pe = paper_scaled_offset(n0, e0, heading0, heading1)
    return math.hypot(pn - n1, pe - e1)


@given(st.floats(-15, 15), st.floats(1, 89), st.floats(-180, 180))
def test_paper_scaling_is_exact_abeam(right: float, heading0: float, heading1: float) -> None:
    assert paper_error_m((0.0, right), heading0, heading1) < 1e-9


def test_paper_scaling_is_off_for_points_not_abeam() -> None:
    bucket = (6.0, 0.6)  # 6 m ahead of the antenna, 0.6 m right: a grab point
    assert paper_error_m(bucket, 30.0, 30.0) < 1e-12  # no turn, no error
    assert 0.23 < paper_error_m(bucket, 30.0, 31.0) < 0.25  # one degree: 24 cm
    assert 3.5 < paper_error_m(bucket, 30.0, 45.0) < 3.7  # fifteen: 3.6 m
    assert paper_error_m(bucket, 30.0, 120.0) > 13.8  # a right angle: 13.9 m
    assert 2.9 < paper_error_m(bucket, 1.0, 1.5) < 3.1  # near a right angle it blows up
    assert paper_error_m(bucket, 89.0, 85.0) > 23.0


@pytest.mark.parametrize("heading0", [0.0, 90.0, 180.0, -90.0])
def test_paper_scaling_fails_at_right_angles(heading0: float) -> None:
    with pytest.raises(ZeroDivisionError):
        paper_scaled_offset(3.0, 4.0, heading0, 10.0)
