"""The output guard: the last check before a set-point is sent."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from bridge.guidance.gates import Geofence, setpoint_problem
from bridge.guidance.setpoint import SetPoint
from protocol.geodesy import local_point

HOME = (32.0, -117.0, 10.0)
FENCE = Geofence(*HOME, radius_m=100.0, max_height_m=30.0)


def at(north_m: float, alt_m: float = 14.0) -> SetPoint:
    lat, lon = local_point(HOME[0], HOME[1], north_m, 0.0)
    return SetPoint(0.0, lat, lon, alt_m, 1.0, -1.0, 0.5, 90.0)


def test_a_setpoint_inside_passes() -> None:
    assert setpoint_problem(at(50.0), FENCE) == ""
    assert setpoint_problem(at(50.0), None) == ""  # no take-off point yet: values only


@pytest.mark.parametrize(
    "name", ["lat_deg", "lon_deg", "alt_m", "v_north_m_s", "v_east_m_s", "v_down_m_s", "yaw_deg"]
)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_a_value_not_finite_is_refused(name: str, value: float) -> None:
    sp = replace(at(10.0), **{name: value})
    assert setpoint_problem(sp, FENCE) == f"{name} is not finite"
    assert setpoint_problem(sp, None) == f"{name} is not finite"


def test_too_large_for_the_wire_or_not_on_earth() -> None:
    assert setpoint_problem(replace(at(1.0), v_down_m_s=1e39), None) == "v_down_m_s is out of range"
    assert setpoint_problem(replace(at(1.0), lat_deg=91.0), None) == "not a position on the Earth"


def test_outside_the_fence_is_refused_and_a_clamped_one_is_not() -> None:
    assert setpoint_problem(at(150.0), FENCE).startswith("outside the geofence: 150.0 m from")
    assert "high" in setpoint_problem(at(10.0, alt_m=10.0 + 31.0), FENCE)
    assert "below take-off" in setpoint_problem(at(10.0, alt_m=10.0 - 31.0), FENCE)
    clamped, alarm = FENCE.clamp(at(400.0, alt_m=99.0))
    assert alarm and setpoint_problem(clamped, FENCE) == ""  # on the edge: inside


def test_a_fence_not_finite_contains_nothing() -> None:
    fence = replace(FENCE, alt_m=math.nan)
    assert setpoint_problem(at(1.0), fence) == "outside the geofence: the geofence is not finite"
