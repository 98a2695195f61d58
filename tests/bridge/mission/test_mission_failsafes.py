"""Failsafes: stale and missing targets, heartbeat loss, degraded GPS, spoofed jumps, geofence."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import pytest

from bridge.mission import Land, Phase, SendSetPoint
from protocol.geodesy import local_offset

Factory = Callable[..., Any]


def _start_and_reach(w: Any, phase: Phase, leg: int = 0) -> None:
    w.operator("start")
    w.run(lambda w: w.mission.phase is phase and w.mission.leg_index == leg, max_s=200)


def _finish(w: Any) -> None:
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)


def test_targets_cut_mid_descent_climb_then_resume(world_factory: Factory) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.DESCEND)
    for _ in range(40):  # 2 s into the descent
        w.step()
    low = w.heli.alt_m
    cut = w.now
    w.targets_off = lambda t: cut <= t < cut + 2.0
    w.run(lambda w: w.now >= cut + 2.0, max_s=3)
    assert "targets stale" in w.names("alarm")
    assert w.mission.phase is Phase.ALIGN
    assert w.heli.alt_m > low + 0.5  # climbing to safety, not descending
    _finish(w)
    assert w.mission.report.delivered == [1, 2, 3, 4]
    assert "targets fresh again" in w.names("info")


@pytest.mark.parametrize(
    ("action", "phases"),
    [
        ("hold", ["hold"]),
        ("return", ["returning", "landing", "done"]),
        ("land", ["landing", "done"]),
    ],
)
def test_targets_missing_trigger_the_configured_action(
    world_factory: Factory, action: str, phases: list[str]
) -> None:
    w = world_factory(missing_action=action)
    _start_and_reach(w, Phase.TRANSIT, leg=1)
    cut = w.now
    w.targets_off = lambda t: t >= cut
    w.run(lambda w: w.now >= cut + 25.0, max_s=30)  # the flight home takes about 20 s
    alarms = [r for r in w.records if r.name == "targets missing"]
    assert len(alarms) == 1 and alarms[0].time_s - cut == pytest.approx(5.0, abs=0.1)
    after = [r.name for r in w.records if r.kind == "state" and r.time_s >= alarms[0].time_s]
    assert after == phases
    if action == "land":
        assert any(isinstance(c, Land) for c in w.commands)


@pytest.mark.parametrize("action", ["return", "land"])
def test_the_targets_alarms_clear_once_fresh_even_after_the_mission_ended(
    world_factory: Factory, action: str
) -> None:
    """A link back after the landing it caused (the mission DONE): the targets alarms end,
    so no alarm stays active on a finished mission."""
    w = world_factory(missing_action=action)
    _start_and_reach(w, Phase.TRANSIT, leg=1)
    cut = w.now
    back = {"at": math.inf}
    w.targets_off = lambda t: cut <= t < back["at"]
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=120)
    assert "targets missing" in w.mission.alarms.active
    back["at"] = w.now
    w.run(lambda w: w.now >= back["at"] + 2.0, max_s=3)
    assert w.mission.alarms.active == {}
    cleared = [r for r in w.records if r.kind == "cleared" and r.time_s >= back["at"]]
    assert {r.name for r in cleared} == {"targets stale", "targets missing"}
    assert "targets fresh again" in [r.name for r in w.records if r.time_s >= back["at"]]
    assert w.mission.phase is Phase.DONE


def test_missing_hold_waits_for_the_operator(world_factory: Factory) -> None:
    w = world_factory(missing_action="hold")
    _start_and_reach(w, Phase.TRANSIT, leg=1)
    cut = w.now
    w.targets_off = lambda t: cut <= t < cut + 8.0
    w.run(lambda w: w.now >= cut + 12.0, max_s=13)
    assert w.mission.phase is Phase.HOLD
    w.operator("resume")
    _finish(w)
    assert w.mission.report.delivered == [1, 2, 3, 4]


def test_heartbeat_loss_raises_alarm_and_waits(world_factory: Factory) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.TRANSIT, leg=2)
    lost = w.now
    w.heartbeat_off = lambda t: lost <= t < lost + 8.0
    w.run(lambda w: "vehicle heartbeat lost" in w.names("alarm"), max_s=4)
    alarm_t, phase = w.now, w.mission.phase
    assert 2.0 <= alarm_t - lost <= 3.1  # 3 s after the last heartbeat (sent at 1 Hz)
    idx = len(w.commands)
    w.run(lambda w: w.now >= lost + 7.9, max_s=7)
    during = w.commands[idx:]
    assert all(not isinstance(c, SendSetPoint) for c in during)  # the mission waits
    assert [r for r in w.records if r.kind == "state" and r.time_s > alarm_t] == []
    assert w.mission.phase is phase
    _finish(w)
    assert "vehicle heartbeat back" in w.names("info")
    assert w.mission.report.delivered == [1, 2, 3, 4]


def test_gps_degraded_means_no_descent_until_it_recovers(world_factory: Factory) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.DESCEND, leg=2)
    bad = w.now
    w.platform_fix = lambda t: 3 if bad <= t < bad + 15.0 else 6
    w.run(lambda w: w.now >= bad + 14.0, max_s=15)
    states = [r.name for r in w.records if r.kind == "state" and r.time_s > bad]
    assert states == ["align"]
    assert "platform GPS degraded" in w.names("alarm")
    _finish(w)
    assert "platform GPS recovered" in w.names("info")
    assert w.mission.report.delivered == [1, 2, 3, 4]


def test_spoofed_jump_is_rejected_and_setpoints_stay_smooth(world_factory: Factory) -> None:
    w = world_factory()
    _start_and_reach(w, Phase.ALIGN, leg=1)
    tick = round(w.now / w.dt)
    w.spoof_at = {tick + 3, tick + 4}
    start = len(w.commands)
    for _ in range(20):
        w.step()
    # two frames rejected, one disagreement episode: one alarm (not one per frame, issue 11)
    assert w.mission.guidance.gate.rejected == 2
    assert w.names("alarm").count("target jump") == 1
    sps = [c.setpoint for c in w.commands[start:] if isinstance(c, SendSetPoint)]
    steps = [
        math.hypot(*local_offset(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg))
        for a, b in itertools.pairwise(sps)
    ]
    assert max(steps) < 0.5  # 2 m/s at 20 Hz (a skipped frame doubles it), never 111 m
    _finish(w)


def test_geofence_clamps_and_alarms_once(world_factory: Factory) -> None:
    w = world_factory(fence_radius_m=35.0)
    w.operator("start")
    w.run(lambda w: "geofence" in w.names("alarm"), max_s=200)
    for _ in range(100):
        w.step()
    assert w.names("alarm").count("geofence") == 1
    home = w.mission.home
    for c in w.commands:
        if isinstance(c, SendSetPoint):
            dn, de = local_offset(
                home.lat_deg, home.lon_deg, c.setpoint.lat_deg, c.setpoint.lon_deg
            )
            assert math.hypot(dn, de) <= 35.0 + 1e-6
