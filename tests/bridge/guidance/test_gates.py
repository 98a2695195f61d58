"""The jump gate and the geofence."""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from bridge.guidance import Geofence, JumpGate, SetPoint, max_jump_m
from protocol.geodesy import local_offset, local_point

sys.path.insert(0, str(Path(__file__).parent))
from mission_world import LAT0, LON0, Platform


def test_normal_motion_passes_and_a_jump_is_rejected() -> None:
    gate = JumpGate(max_speed_m_s=5.0, margin_m=0.5)
    p = Platform(speed_m_s=2.0, turn_deg_s=10.0)
    for i in range(40):
        assert gate.check(p.targets(i), i * 0.05).accepted
        p.step(0.05)
    t = p.targets(40)
    spoofed = replace(t, points=tuple((lat + 1e-4, lon) for lat, lon in t.points))  # ~11 m
    verdict = gate.check(spoofed, 2.0)
    assert not verdict.accepted and "jumped 11." in verdict.alarm
    assert gate.rejected == 1
    assert gate.check(t, 2.0).accepted  # the true frame still passes


def test_allowance_grows_with_time() -> None:
    gate = JumpGate(max_speed_m_s=5.0, margin_m=0.5)
    t = Platform().targets(0)
    moved = replace(t, points=tuple((lat + 9e-5, lon) for lat, lon in t.points))  # ~10 m
    assert gate.check(t, 0.0).accepted
    assert not gate.check(moved, 1.0).accepted  # 5.5 m allowed
    assert gate.check(moved, 2.0).accepted  # 10.5 m allowed


def test_max_jump_counts_rotation() -> None:
    a = Platform(heading_deg=0.0).targets(0)
    b = Platform(heading_deg=10.0).targets(0)
    # points 6.07 m from the antenna swing 2 * 6.07 * sin(5 deg) = 1.06 m
    assert max_jump_m(a, b) == pytest.approx(
        2 * math.hypot(0.9, 6.0) * math.sin(math.radians(5)), rel=1e-3
    )


def test_geofence_clamps_radius_and_height() -> None:
    fence = Geofence(LAT0, LON0, 10.0, radius_m=50.0, max_height_m=20.0)
    lat, lon = local_point(LAT0, LON0, 60.0, 80.0)  # 100 m out
    sp = SetPoint(1.0, lat, lon, 45.0, 1.0, 2.0, -0.5, 90.0)
    out, alarm = fence.clamp(sp)
    dn, de = local_offset(LAT0, LON0, out.lat_deg, out.lon_deg)
    assert math.hypot(dn, de) == pytest.approx(50.0, abs=1e-3)
    assert (dn / de) == pytest.approx(60.0 / 80.0)
    assert out.alt_m == 30.0 and out.v_north_m_s == 0.0 and out.v_east_m_s == 0.0
    assert out.v_down_m_s == 0.0 and out.yaw_deg == 90.0
    assert "100.0 m from take-off" in alarm and "35.0 m high" in alarm


def test_geofence_leaves_inside_points_alone() -> None:
    fence = Geofence(LAT0, LON0, 10.0)
    lat, lon = local_point(LAT0, LON0, 30.0, -20.0)
    sp = SetPoint(0.0, lat, lon, 25.0, 1.0, 1.0)
    assert fence.clamp(sp) == (sp, "")
