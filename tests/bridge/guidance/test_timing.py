"""Timing from the platform's own timeline, and the link latency estimated online.

The frames come from a rigid platform turning steadily (mission_world.Platform); their arrival
stamps are what a station would see: on time, in a burst after a stall, with gaps and with a
sequence number that wraps. No clock is read: every time is an argument.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from bridge.guidance import Guidance, GuidanceConfig, LinkTiming
from bridge.guidance.latency import GPS_EPOCH_UNIX_S, GPS_UTC_LEAP_S, LatencyEstimator, gps_time_s
from bridge.guidance.targeting import FIX_PERIOD_S, JitterCorrection, PlatformTimeline
from bridge.guidance.track import STATUS_WIRE_BYTES, TARGETS_WIRE_BYTES, transmission_time_s
from protocol.messages import Status

sys.path.insert(0, str(Path(__file__).parent))
from mission_world import OFFSETS, Platform

#: The car cannot turn faster than this (issue 13).
CAR_MAX_TURN_DEG_S = 27.0
TIMING = LinkTiming(platform_baud=57_600, fix_latency_s=0.05)
TX = transmission_time_s(TARGETS_WIRE_BYTES, 57_600)


def _on_time(k: int) -> float:
    """When fix k's frame arrives with no jitter."""
    return k * FIX_PERIOD_S + TIMING.fix_latency_s + TX


def _fly(arrivals: list[float], fixes: list[int] | None = None) -> tuple[Guidance, list[float]]:
    """The frames of fixes ``fixes`` (default 0, 1, ...) of a platform turning at 10 deg/s,
    sent one after the other (seq 0, 1, ...) and arriving at ``arrivals``; the turn rates."""
    g = Guidance(GuidanceConfig(timing=TIMING), OFFSETS)
    p = Platform(speed_m_s=2.0, turn_deg_s=10.0, heading_deg=170.0)
    rates, last = [], 0
    for seq, arrival in enumerate(arrivals):
        fix = seq if fixes is None else fixes[seq]
        p.step((fix - last) * FIX_PERIOD_S)
        last = fix
        assert g.accept(p.targets(seq % 256), arrival).accepted, seq
        assert g.fix is not None
        rates.append(g.fix.motion.turn_rate_deg_s)
    return g, rates


def test_a_burst_of_ten_frames_gives_no_turn_rate_the_car_cannot_make() -> None:
    # Frames 40-49 held up by a busy station, then handed over together (1 ms apart): by
    # arrival, 0.5 degrees of heading in 1 ms is 500 deg/s.
    arrivals = [_on_time(k) for k in range(80)]
    for k in range(40, 50):
        arrivals[k] = _on_time(49) + (k - 40) * 0.001
    g, rates = _fly(arrivals)
    assert max(abs(r) for r in rates) <= CAR_MAX_TURN_DEG_S
    assert rates[49] == pytest.approx(10.0, abs=0.5)
    assert rates[-1] == pytest.approx(10.0, abs=0.1)
    assert g.fix is not None and g.fix.fix_time_s == pytest.approx(79 * FIX_PERIOD_S)


def test_late_frames_keep_their_fix_times() -> None:
    # Up to the jitter correction's 0.5 s of lag, a late frame is timed as its fix.
    timeline = PlatformTimeline()
    stamps = [timeline.stamp(k, _on_time(k) + (0.3 if k % 7 == 3 else 0.0)) for k in range(30)]
    assert [round(r, 6) for r, _ in stamps] == [round(k * FIX_PERIOD_S, 6) for k in range(30)]
    assert all(a == pytest.approx(_on_time(k), abs=1e-6) for k, (_, a) in enumerate(stamps))


def test_seq_wraps_and_counts_lost_frames_not_other_messages() -> None:
    timeline = PlatformTimeline()
    seq, remote = 250, []
    for k in range(12):
        if k == 4:
            timeline.other(seq & 0xFF)  # a STATUS took a seq between two TARGETS
            seq += 1
        if k == 8:
            seq += 2  # two frames lost to the radio: two fixes
        remote.append(timeline.stamp(seq & 0xFF, _on_time(k + (2 if k >= 8 else 0)))[0])
        seq += 1
    fixes = [round(r / FIX_PERIOD_S) for r in remote]
    assert fixes == [0, 1, 2, 3, 4, 5, 6, 7, 10, 11, 12, 13]


def test_a_forged_seq_is_counted_by_arrival() -> None:
    timeline = PlatformTimeline()
    for k in range(10):
        timeline.stamp(k, _on_time(k))
    forged, _ = timeline.stamp(200, _on_time(9) + 0.01)  # 190 fixes in 10 ms: not possible
    after, _ = timeline.stamp(10, _on_time(10))
    assert round(forged / FIX_PERIOD_S) == 10
    assert round(after / FIX_PERIOD_S) == 11


def test_a_long_silence_restarts_the_turn_rate() -> None:
    fixes = list(range(20)) + list(range(80, 100))  # no fix for 3 s (a GPS dropout)
    _, rates = _fly([_on_time(k) for k in fixes], fixes)
    assert rates[20] == 0.0  # the first frame after 3 s says nothing of the turn yet
    assert rates[-1] == pytest.approx(10.0, abs=0.1)


def test_jitter_correction_takes_the_least_delay_and_clamps_the_lag() -> None:
    jc = JitterCorrection(max_lag_s=0.5, convergence=10)
    assert jc.correct(0.0, 0.2) == pytest.approx(0.2)
    assert jc.correct(0.05, 0.15) == pytest.approx(0.15)  # less delay: the offset follows
    assert jc.correct(0.10, 0.9) == pytest.approx(0.4)  # 0.75 s late: taken as 0.5 s late
    assert jc.offset_s == pytest.approx(0.3)


# --- the latency, estimated online ------------------------------------------------------------

UNIX0 = 1_700_000_000.0  # the station's clock reads t; UTC is UNIX0 + t


def _tow_ms(station_s: float) -> int:
    return round((gps_time_s(UNIX0 + station_s) % 604_800.0) * 1000.0)


def _status(fix_station_s: float, seq: int, fix_type: int = 6) -> Status:
    tow = _tow_ms(fix_station_s)
    return Status(0.0, 0.0, 0.0, 0.0, 0.0, tow, fix_type, 18, 0.7, 0x0B, 1, seq)


def _mission_link(g: Guidance, latency_s: float, seconds: float, system_time: bool) -> None:
    """A platform sending TARGETS at 20 Hz and STATUS at 5 Hz right after its TARGETS (so it
    waits behind it on the line), through a link with ``latency_s``; SYSTEM_TIME at 1 Hz."""
    p = Platform(speed_m_s=2.0)
    status_tx = transmission_time_s(STATUS_WIRE_BYTES, 57_600)
    seq = 0
    for k in range(round(seconds / FIX_PERIOD_S)):
        fix_s = k * FIX_PERIOD_S
        sent = fix_s + 0.05  # the platform's own delay from fix to first byte
        g.accept(p.targets(seq & 0xFF), sent + TX + latency_s)
        seq += 1
        if k % 4 == 0:
            g.on_status(_status(fix_s, seq & 0xFF), sent + TX + status_tx + latency_s)
            seq += 1
        if system_time and k % 20 == 0:
            g.gps_clock(gps_time_s(UNIX0 + fix_s), fix_s + 0.003)  # 3 ms on the vehicle link
        p.step(FIX_PERIOD_S)


def test_latency_is_estimated_from_status_and_system_time() -> None:
    g = Guidance(GuidanceConfig(timing=TIMING), OFFSETS)
    _mission_link(g, latency_s=0.1, seconds=10.0, system_time=True)
    assert g.latency_estimated
    # the truth: 50 ms from fix to first byte and 100 ms the radio holds each frame
    # less the 3 ms the GPS time took over the vehicle link (the GPS clock looks that late)
    assert g.latency_s == pytest.approx(0.147, abs=0.001)
    told = g.latency_note(10.0)
    assert told is not None and told[0] == "latency estimated" and "0.147 s" in told[1]
    assert g.latency_note(40.0) is None  # once, and no warning after it
    assert g.fix is not None and g.fix.fix_time_s == pytest.approx(
        g.fix.arrival_s - TX - 0.15, abs=0.005
    )


def test_without_gps_time_one_warning_and_the_configured_latency() -> None:
    g = Guidance(GuidanceConfig(timing=TIMING), OFFSETS)
    _mission_link(g, latency_s=0.1, seconds=10.0, system_time=False)
    assert not g.latency_estimated and g.latency_s == TIMING.fix_latency_s
    assert g.latency_note(20.0) is None  # not yet 30 s since the first STATUS
    warning = g.latency_note(31.0)
    assert warning is not None and warning[0] == "latency not estimated"
    assert "SYSTEM_TIME" in warning[1] and "0.050 s" in warning[1]
    assert g.latency_note(60.0) is None  # once


def test_estimator_ignores_statuses_without_a_fix_and_clocks_that_disagree() -> None:
    est = LatencyEstimator(needed=3)
    est.clock(gps_time_s(UNIX0), 0.0)
    est.status(_tow_ms(0.0), 1, 0.1, 0.0)  # no fix: its time of week is an old fix's
    est.status(_tow_ms(-60.0), 6, 0.1, 0.0)  # a minute old: not this link's latency
    assert est.estimate_s is None and "disagree" in est.why_not
    for k in range(3):
        est.status(_tow_ms(k), 6, k + 0.12 + 0.01 * k, 0.01)
    assert est.estimate_s == pytest.approx(0.11, abs=1e-5)


def test_gps_time_counts_the_leap_seconds() -> None:
    assert gps_time_s(GPS_EPOCH_UNIX_S) == GPS_UTC_LEAP_S
