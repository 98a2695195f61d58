"""The jump gate and the geofence."""

from __future__ import annotations

import math
import random
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from bridge.guidance import (
    GateConfig,
    Geofence,
    Guidance,
    GuidanceConfig,
    JumpGate,
    LinkTiming,
    SetPoint,
    max_jump_m,
)
from protocol.geodesy import local_offset, local_point
from protocol.messages import Targets

sys.path.insert(0, str(Path(__file__).parent))
from mission_world import LAT0, LON0, OFFSETS, Platform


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


# --- the gate cannot be walked (issue 11) ---------------------------------------------------


def _shifted(t: Targets, east_m: float) -> Targets:
    pts = tuple(local_point(lat, lon, 0.0, east_m) for lat, lon in t.points)
    return replace(t, points=pts)


def _off_m(a: Targets, b: Targets) -> float:
    return max_jump_m(a, b)


def _genuine_at(p: Platform, t0: float, t: float) -> Targets:
    q = replace(p)
    q.step(t - t0)
    return q.targets(0)


def _drag(gate: JumpGate, with_genuine: bool, seconds: float = 4.0) -> list[float]:
    """20 Hz genuine frames and 150 Hz frames each 0.3-0.5 m further east than the last.

    Returns how far every accepted frame was from the genuine points at its time.
    """
    rng = random.Random(11)
    p = Platform(speed_m_s=2.0, turn_deg_s=3.0)
    for i in range(20):  # one second of genuine track first
        assert gate.check(p.targets(i), i * 0.05).accepted
        p.step(0.05)
    t0, shift, off = 1.0, 0.0, []
    events: list[tuple[float, bool]] = [(t0 + k / 20, True) for k in range(int(seconds * 20))]
    events += [(t0 + 0.001 + k / 150, False) for k in range(int(seconds * 150))]
    for t, genuine in sorted(events):
        if genuine and not with_genuine:
            continue
        truth = _genuine_at(p, t0, t)
        frame = truth
        if not genuine:
            shift += rng.uniform(0.3, 0.5)
            frame = _shifted(truth, shift)
        if gate.check(frame, t).accepted:
            off.append(_off_m(frame, truth))
    return off


@pytest.mark.parametrize("with_genuine", [True, False])
def test_a_drag_at_150_hz_does_not_walk_the_gate(with_genuine: bool) -> None:
    gate = JumpGate(max_speed_m_s=5.0, margin_m=0.5)
    off = _drag(gate, with_genuine)
    assert max(off, default=0.0) <= 0.5 + 1e-6  # never more than the margin off the truth
    assert gate.rejected > 500  # nearly all of the 600 dragged frames
    assert gate.episodes == 1  # one disagreement, however many frames
    if with_genuine:
        assert len(off) >= 80  # the genuine frames still pass


def test_a_claimed_velocity_that_disagrees_with_the_points_is_rejected() -> None:
    gate = JumpGate()
    p = Platform(speed_m_s=2.0)
    for i in range(20):
        assert gate.check(p.targets(i), i * 0.05).accepted
        p.step(0.05)
    t = p.targets(20)
    fast = replace(t, v_north_m_s=t.v_north_m_s - 2.0)
    verdict = gate.check(fast, 1.0)
    assert not verdict.accepted and "velocity 2.0 m/s off" in verdict.alarm
    over = replace(t, v_east_m_s=6.0)
    assert not gate.check(over, 1.0).accepted  # faster than the platform can go
    assert gate.check(t, 1.0).accepted


def test_a_genuine_jump_settles_after_the_settle_time() -> None:
    gate = JumpGate(config=GateConfig(settle_s=3.0))
    p = Platform(speed_m_s=2.0)
    for i in range(20):
        assert gate.check(p.targets(i), i * 0.05).accepted
        p.step(0.05)
    p.east_m += 6.0  # a new survey, an RTK re-fix: every frame from now on is 6 m east
    verdicts = []
    for i in range(20, 120):
        verdicts.append((i * 0.05, gate.check(p.targets(i), i * 0.05)))
        p.step(0.05)
    first = next(t for t, v in verdicts if v.accepted)
    assert first == pytest.approx(1.0 + 3.0)  # rejected until the new track held 3 s
    assert sum(bool(v.alarm) for _, v in verdicts) == 1
    notes = [v.note_name for _, v in verdicts if v.note_name]
    assert notes == ["targets re-anchored"]
    assert all(v.accepted for t, v in verdicts if t >= first)


def test_a_consistent_fake_beside_the_genuine_stream_never_takes_over() -> None:
    gate = JumpGate()
    p = Platform(speed_m_s=2.0)
    accepted_fakes = 0
    for i in range(400):  # 20 s; from 1 s on a self-consistent track 8 m east as well
        t = p.targets(i)
        assert gate.check(t, i * 0.05).accepted
        if i >= 20:
            accepted_fakes += gate.check(_shifted(t, 8.0), i * 0.05 + 0.01).accepted
        p.step(0.05)
    assert accepted_fakes == 0 and gate.episodes == 1
    assert gate.disagreement_s(20.0) > 18.0  # one long disagreement: the mission holds


def test_a_gap_in_the_genuine_stream_is_bridged_by_dead_reckoning() -> None:
    gate = JumpGate()
    p = Platform(speed_m_s=4.0)
    assert gate.check(p.targets(0), 0.0).accepted
    p.step(3.0)  # 12 m on, straight: exactly where the track says
    assert gate.check(p.targets(1), 3.0).accepted


def test_the_predicted_point_glides_after_a_re_anchor() -> None:
    cfg = GuidanceConfig(timing=LinkTiming(platform_baud=None), glide_speed_m_s=2.0)
    g = Guidance(cfg, OFFSETS)
    p = Platform(speed_m_s=0.0)
    for i in range(20):
        g.accept(p.targets(i), i * 0.05)
    before = g.predict(1, 0.95)
    p.east_m += 6.0
    t = 1.0
    while not g.accept(p.targets(0), t).accepted:
        t = round(t + 0.05, 6)
    assert t == pytest.approx(4.0)

    def moved(at: float) -> float:
        now = g.predict(1, at)
        return math.hypot(*local_offset(before.lat_deg, before.lon_deg, now.lat_deg, now.lon_deg))

    assert moved(t) == pytest.approx(0.5, abs=1e-6)  # the margin at once
    assert moved(t + 1.0) == pytest.approx(2.5, abs=1e-6)  # then 2 m/s
    assert moved(t + 5.0) == pytest.approx(6.0, abs=1e-6)  # and there


def test_gate_config_refuses_nonsense() -> None:
    with pytest.raises(ValueError, match="settle_s must be positive"):
        GateConfig(settle_s=0.0)
    with pytest.raises(ValueError, match="glide_speed_m_s"):
        GuidanceConfig(glide_speed_m_s=9.0)


def test_a_non_finite_frame_is_rejected() -> None:
    gate = JumpGate()
    t = Platform().targets(0)
    assert gate.check(t, 0.0).accepted
    bad = replace(t, points=((math.inf, 0.0), *t.points[1:]))
    assert not gate.check(bad, 0.05).accepted
    assert not gate.check(replace(t, heading_deg=math.nan), 0.1).accepted
    assert gate.check(t, 0.15).accepted
