"""The prediction maths against a rigid platform's true future points."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from bridge.guidance import Guidance, GuidanceConfig, LinkTiming, TurnRateEstimator
from bridge.guidance.track import (
    TARGETS_WIRE_BYTES,
    Motion,
    displacement_ne,
    transmission_time_s,
    velocity_ne,
)
from protocol.geodesy import local_offset

sys.path.insert(0, str(Path(__file__).parent))
from mission_world import OFFSETS, Platform

HORIZON = 0.2


def _feed(g: Guidance, p: Platform, timing: LinkTiming, seconds: float = 1.0) -> float:
    """Feed frames at 20 Hz; returns the time the last fix was taken."""
    tx = transmission_time_s(TARGETS_WIRE_BYTES, timing.platform_baud)
    t = 0.0
    for i in range(round(seconds * 20)):
        if i:
            p.step(0.05)
            t += 0.05
        assert g.accept(p.targets(i % 256), t + tx + timing.fix_latency_s).accepted
    return t


def _errors(g: Guidance, p: Platform, at_s: float) -> list[float]:
    truth = p.points()
    out = []
    for k in range(1, 9):
        q = g.predict(k, at_s)
        dn, de = local_offset(truth[k - 1][0], truth[k - 1][1], q.lat_deg, q.lon_deg)
        out.append(math.hypot(dn, de))
    return out


@pytest.mark.parametrize("turn", [0.0, 3.0, -8.0, 15.0])
def test_prediction_within_1cm_for_200ms(turn: float) -> None:
    timing = LinkTiming(platform_baud=57_600, fix_latency_s=0.02, lead_s=0.1)
    g = Guidance(GuidanceConfig(timing=timing), OFFSETS)
    p = Platform(speed_m_s=2.0, turn_deg_s=turn, heading_deg=170.0)
    t_fix = _feed(g, p, timing)
    assert g.fix is not None and g.fix.fix_time_s == pytest.approx(t_fix)
    assert g.fix.motion.turn_rate_deg_s == pytest.approx(turn, abs=1e-6)
    p.step(HORIZON)
    assert max(_errors(g, p, t_fix + HORIZON)) < 0.01


def test_without_compensation_error_is_v_times_latency() -> None:
    timing = LinkTiming(platform_baud=None, lead_s=0.0)
    g = Guidance(GuidanceConfig(timing=timing, compensate=False), OFFSETS)
    p = Platform(speed_m_s=2.0, heading_deg=30.0)
    t_fix = _feed(g, p, timing)
    p.step(HORIZON)
    for e in _errors(g, p, t_fix + HORIZON):
        assert e == pytest.approx(2.0 * HORIZON, abs=1e-3)


def test_translation_alone_misses_a_turning_platform() -> None:
    """Without the survey offsets the points are translated, not swung round the antenna."""
    timing = LinkTiming(platform_baud=None, lead_s=0.0)
    g = Guidance(GuidanceConfig(timing=timing))  # no offsets: arms unknown
    p = Platform(speed_m_s=2.0, turn_deg_s=10.0)
    t_fix = _feed(g, p, timing)
    p.step(HORIZON)
    errors = _errors(g, p, t_fix + HORIZON)
    # points 6 m abeam swing 6 m * 2 deg = 21 cm in 0.2 s
    assert min(errors) > 0.15


def test_setpoint_effect_time_and_heights() -> None:
    timing = LinkTiming(platform_baud=57_600, vehicle_baud=57_600, lead_s=0.1)
    cfg = GuidanceConfig(timing=timing, hook_length_m=2.5)
    g = Guidance(cfg, OFFSETS)
    p = Platform(speed_m_s=2.0, turn_deg_s=5.0)
    _feed(g, p, timing)
    now = 0.95 + transmission_time_s(TARGETS_WIRE_BYTES, 57_600)
    sp = g.setpoint(3, 0.3, 11.0, now, v_down_m_s=0.5)
    assert sp.time_s == pytest.approx(now + 65 * 10 / 57_600 + 0.1)
    assert sp.alt_m == pytest.approx(11.0 + 0.3 + 2.5)
    assert sp.v_down_m_s == 0.5
    assert sp.yaw_deg == pytest.approx(p.heading_deg + 5.0 * (sp.time_s - 0.95), abs=1e-6)
    p.step(sp.time_s - 0.95)
    vn, ve = p.point_velocity(3)
    # the feed-forward is the point's own velocity then (antenna velocity plus the swing)
    assert math.hypot(sp.v_north_m_s - vn, sp.v_east_m_s - ve) < 1e-3


def test_transmission_time() -> None:
    assert transmission_time_s(57, 57_600) == pytest.approx(0.0098958, rel=1e-4)
    assert transmission_time_s(57, None) == 0.0


def test_turn_rate_across_the_wrap() -> None:
    est = TurnRateEstimator(window_s=0.3)
    for i in range(10):
        est.update(i * 0.05, ((175.0 + 4.0 * i * 0.05 * 10) + 180.0) % 360.0 - 180.0)
    assert est.rate_deg_s == pytest.approx(40.0)


def test_turn_rate_restarts_after_gap() -> None:
    est = TurnRateEstimator(window_s=0.3, max_gap_s=1.0)
    est.update(0.0, 0.0)
    est.update(0.1, 1.0)
    assert est.update(5.0, 90.0) == 0.0


def test_displacement_is_continuous_at_zero_turn() -> None:
    arm = (0.5, -6.0)
    a = displacement_ne(Motion(1.0, 2.0, 0.0, 1e-9), arm, 0.3)
    b = displacement_ne(Motion(1.0, 2.0, 0.0, 1e-3), arm, 0.3)
    assert a == pytest.approx((0.3, 0.6), abs=1e-9)
    assert b == pytest.approx(a, abs=1e-4)
    assert velocity_ne(Motion(1.0, 2.0, 0.0, 0.0), arm, 0.3) == (1.0, 2.0)


def test_predict_without_targets_is_an_error() -> None:
    with pytest.raises(LookupError):
        Guidance().predict(1, 0.0)
    with pytest.raises(ValueError):
        Guidance(offsets=OFFSETS[:3])
