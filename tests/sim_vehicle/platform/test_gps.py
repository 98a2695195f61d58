"""GPS fix qualities, their noise and wander, latency, dropouts, INS heading, repeatability."""

from __future__ import annotations

import itertools
import math
import random
import statistics

import pytest

from protocol import Decoder, Message, Status, Targets
from sim_vehicle.gps import QUALITIES, GpsModel, InsHeading
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.world import PlatformSim


def _errors(quality: str, seconds: float, seed: int = 1) -> list[tuple[float, float]]:
    gps = GpsModel(QUALITIES[quality], random.Random(seed))
    out: list[tuple[float, float]] = []
    for k in range(round(seconds * 20)):
        fix = gps.fix(k * 0.05, (0.0, 0.0, 0.0), (0.0, 0.0))
        assert fix is not None
        out.append((fix.north_m, fix.east_m))
    return out


@pytest.mark.parametrize(
    ("quality", "low_m", "high_m"),
    [
        ("rtk", 0.01, 0.02),  # RTK fixed: 1-2 cm
        ("float", 0.10, 0.30),  # RTK float: 10-30 cm
        ("dgps", 0.35, 0.80),  # DGPS: about half a metre
    ],
)
def test_fix_spread_is_what_the_quality_asks_for(quality: str, low_m: float, high_m: float) -> None:
    errs = _errors(quality, 3000.0)
    sigma = QUALITIES[quality].total_sigma_m
    for axis in (0, 1):
        sd = statistics.pstdev(e[axis] for e in errs)
        assert sd == pytest.approx(sigma, rel=0.25)
    horizontal_rms = math.sqrt(statistics.fmean(n * n + e * e for n, e in errs))
    assert low_m <= horizontal_rms <= high_m


def test_plain_gps_wanders_by_metres_while_rtk_stays_put() -> None:
    def wander(quality: str) -> float:
        errs = _errors(quality, 1800.0, seed=7)
        minute = 20 * 60
        means = [
            statistics.fmean(n for n, _ in errs[i : i + minute])
            for i in range(0, len(errs), minute)
        ]
        return max(means) - min(means)

    assert wander("gps") > 1.0
    assert wander("rtk") < 0.01
    errs = _errors("gps", 120.0)
    steps = [math.dist(a, b) for a, b in itertools.pairwise(errs)]
    assert statistics.fmean(steps) < 1.5  # noise about a slowly moving bias, not a jump per fix


def test_fix_type_satellites_and_hdop_follow_the_quality() -> None:
    seen = {}
    for name, q in QUALITIES.items():
        gps = GpsModel(q, random.Random(2))
        fixes = [gps.fix(k * 0.05, (0.0, 0.0, 0.0), (0.0, 0.0)) for k in range(20 * 600)]
        assert {f.fix_type for f in fixes if f} == {q.fix_type}
        sats = [f.satellites for f in fixes if f]
        assert min(sats) >= q.satellites - 3 and max(sats) <= q.satellites + 3
        assert len(set(sats)) > 1  # satellites come and go
        seen[name] = (statistics.fmean(sats), statistics.fmean(f.hdop for f in fixes if f))
    assert [QUALITIES[n].fix_type for n in ("rtk", "float", "dgps", "gps")] == [6, 5, 4, 3]
    assert seen["rtk"][0] > seen["gps"][0] and seen["rtk"][1] < seen["gps"][1]


def _run(sim: PlatformSim, seconds: float) -> list[tuple[float, Message]]:
    d = Decoder()
    out: list[tuple[float, Message]] = []
    for k in range(round(seconds / sim.dt_s)):
        for f in sim.step(k * sim.dt_s):
            if f.link == 1:
                out += [(f.time_s, m) for m in d.feed(f.data)]
    return out


def test_fix_describes_the_antenna_latency_ago() -> None:
    sim = PlatformSim(PlatformConfig(gps_latency_s=0.05))
    lags = []
    for k in range(200 * 14):
        sim.step(k * sim.dt_s)
        fix = sim.last_fix
        if k > 200 * 6 and k % 10 == 0 and fix is not None:  # at speed on the first leg
            n, e = sim.car.body_point(*sim.geometry.antenna)
            h = sim.car.heading_rad
            lags.append((n - fix.north_m) * math.cos(h) + (e - fix.east_m) * math.sin(h))
            assert fix.valid_time_s == pytest.approx(k * sim.dt_s - 0.05)
    # 2 m/s times 50 ms (plus the half step the car moves after the fix is taken).
    assert statistics.fmean(lags) == pytest.approx(2.0 * 0.05 + 2.0 * 0.005, abs=0.01)


def test_dropout_stops_targets_and_status_shows_no_fix() -> None:
    sim = PlatformSim()
    sim.add_dropout(2.0, 1.0)
    msgs = _run(sim, 16.0)
    targets = [t for t, m in msgs if isinstance(m, Targets)]
    # Fixes valid in [2, 3) are missing; a fix is output 50 ms after it is valid.
    assert not [t for t in targets if 2.05 <= t < 3.05 - 1e-9]
    assert len(targets) == 16 * 20 - 20
    statuses = [(t, m) for t, m in msgs if isinstance(m, Status)]
    assert all(m.fix_type == 6 for t, m in statuses if t < 2.0)
    assert all(m.fix_type == 1 and m.hdop is None for t, m in statuses if 2.1 <= t < 3.0)
    # RTK fixed comes back as RTK float first, for the 10 s the ambiguities take.
    assert all(m.fix_type == 5 for t, m in statuses if 3.1 <= t < 12.9)
    assert all(m.fix_type == 6 for t, m in statuses if t >= 13.1)


def test_quality_can_change_during_a_run() -> None:
    sim = PlatformSim()
    _run(sim, 1.0)
    sim.set_gps_quality("dgps")
    assert sim.last_fix is not None and sim.last_fix.fix_type == 6
    sim.step(sim.time_s + sim.dt_s)  # the next step is a fix
    assert sim.last_fix is not None and sim.last_fix.fix_type == 4
    with pytest.raises(ValueError, match="gps quality must be one of"):
        sim.set_gps_quality("glonass")


def test_ins_heading_has_its_bias_and_noise() -> None:
    ins = InsHeading(random.Random(4), bias_deg=0.15, noise_deg=0.05)
    errs = [math.degrees(ins.heading_rad(0.3) - 0.3) for _ in range(20000)]
    assert statistics.fmean(errs) == pytest.approx(0.15, abs=0.005)
    assert statistics.pstdev(errs) == pytest.approx(0.05, rel=0.05)


def test_gps_tow_advances_with_the_fixes() -> None:
    msgs = _run(PlatformSim(), 2.0)
    tows = [m.gps_tow_ms for _, m in msgs if isinstance(m, Status)]
    assert all(b - a == 200 for a, b in itertools.pairwise(tows))


def test_same_seed_same_run_other_seed_other_run() -> None:
    def capture(seed: int) -> bytes:
        sim = PlatformSim(PlatformConfig(seed=seed, gps="dgps"))
        return b"".join(f.data for k in range(2000) for f in sim.step(k * sim.dt_s))

    assert capture(5) == capture(5)
    assert capture(5) != capture(6)
