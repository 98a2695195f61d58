"""Alarms as states (raised once, cleared once, counted as episodes), the platform GPS's rule
(RTK fixed: as always; RTK float: only while the predicted error allows; DGPS and 3D: no
descent), and the stalled mission that says why. All on the closed world's plain ``now``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from bridge.mission import Phase
from bridge.mission.checks import alignment

Factory = Callable[..., Any]


def _records(w: Any, name: str, kind: str) -> list[Any]:
    return [r for r in w.records if r.name == name and r.kind == kind]


def _over_the_point(w: Any) -> bool:
    a = alignment(w.mission.ctx)
    return a is not None and a[0] <= w.mission.cfg.transit_capture_m


def test_an_alarm_raised_and_cleared_is_one_episode_with_one_clear(world_factory: Factory) -> None:
    w = world_factory()
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.ALIGN, max_s=200)
    cut = w.now
    w.targets_off = lambda t: cut <= t < cut + 2.0  # stale (0.5 s), not missing (5 s)
    w.run(lambda w: "targets stale" in w.mission.alarms.active, max_s=2)
    assert w.mission.alarms.lines()[0].startswith("targets stale: ")
    w.run(lambda w: w.now >= cut + 10.0, max_s=11)
    assert len(_records(w, "targets stale", "alarm")) == 1
    assert len(_records(w, "targets stale", "cleared")) == 1
    assert w.mission.alarms.episodes == {"targets stale": 1}
    assert w.mission.report.alarms == 1
    assert w.mission.alarms.active == {}


def test_targets_missing_clears_when_they_return_even_while_holding(
    world_factory: Factory,
) -> None:
    """Issue 15's console kept ``ALARM targets missing`` after ``targets fresh again``."""
    w = world_factory(missing_action="hold")
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.TRANSIT and w.mission.leg_index == 1, max_s=200)
    cut = w.now
    w.targets_off = lambda t: cut <= t < cut + 8.0
    w.run(lambda w: w.mission.phase is Phase.HOLD, max_s=8)
    assert "targets missing" in w.mission.alarms.active
    w.run(lambda w: w.now >= cut + 9.0, max_s=5)
    assert w.mission.phase is Phase.HOLD  # the operator resumes, not the mission
    assert w.mission.alarms.active == {}
    assert len(_records(w, "targets missing", "cleared")) == 1


def test_dgps_is_one_alarm_no_descent_and_one_clear_when_rtk_returns(
    world_factory: Factory,
) -> None:
    w = world_factory()
    fixed_at = 150.0
    w.platform_fix = lambda t: 4 if t < fixed_at else 6
    w.operator("start")
    w.run(lambda w: w.now >= fixed_at - 1.0, max_s=fixed_at)
    assert w.mission.phase is Phase.PREFLIGHT  # over twice the stall time: no stall alarm
    assert w.mission.alarms.lines() == ("platform GPS degraded: DGPS: no descent",)
    assert "DGPS: no descent" in w.mission.waiting_for
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
    alarms = [r for r in w.records if r.kind == "alarm"]
    assert [(r.name, r.detail) for r in alarms] == [("platform GPS degraded", "DGPS: no descent")]
    cleared = [r for r in w.records if r.kind == "cleared"]
    assert [(r.name, r.time_s >= fixed_at) for r in cleared] == [("platform GPS degraded", True)]
    assert all(r.time_s >= fixed_at for r in w.records if r.name == "descend")
    assert w.mission.report.delivered == [1, 2, 3, 4] and w.mission.report.alarms == 1


def test_rtk_float_refuses_descents_over_the_predicted_error(world_factory: Factory) -> None:
    w = world_factory()
    w.platform_fix = lambda t: 5
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.TRANSIT, max_s=200)  # flies: RTK float is enough
    w.run(lambda w: w.now >= 200.0, max_s=200)
    assert w.mission.phase is Phase.TRANSIT  # over the point, no capture without a descent
    assert "descend" not in w.states()
    assert w.names("alarm") == ["platform GPS degraded"]
    (line,) = w.mission.alarms.lines()
    assert line.startswith("platform GPS degraded: RTK float: descents only while the predicted")
    assert w.mission.waiting_for == (
        "descent refused: platform GPS RTK float: predicted error 0.25 m over 0.12 m"
    )


def test_rtk_float_delivers_when_the_predicted_error_allows(world_factory: Factory) -> None:
    w = world_factory(float_max_error_m=0.3)
    w.platform_fix = lambda t: 5
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
    assert w.mission.report.delivered == [1, 2, 3, 4]
    assert w.names("alarm") == ["platform GPS degraded"]
    assert "within 0.30 m" in _records(w, "platform GPS degraded", "alarm")[0].detail


def test_gps_worsening_mid_flight_is_the_same_alarm_with_its_new_cause(
    world_factory: Factory,
) -> None:
    w = world_factory()
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.ALIGN, max_s=200)
    t0 = w.now
    w.platform_fix = lambda t: 5 if t < t0 + 5.0 else 3
    w.run(lambda w: w.now >= t0 + 10.0, max_s=11)
    assert w.names("alarm") == ["platform GPS degraded"]
    assert w.mission.alarms.lines() == ("platform GPS degraded: 3D: no descent",)
    assert [r.detail for r in w.records if r.kind == "info" and r.name == "platform GPS degraded"]


def test_a_stalled_mission_says_why_within_the_stall_time(world_factory: Factory) -> None:
    w = world_factory(turn_deg_s=18.0, stall_s=30.0)  # over the descent gate's 15 deg/s
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.TRANSIT, max_s=200)
    entered = w.now
    w.run(lambda w: _over_the_point(w), max_s=30)  # closing in is progress; then none
    over = w.now
    w.run(lambda w: any(r.name.startswith("mission stalled") for r in w.records), max_s=35)
    stalls = [r for r in w.records if r.name.startswith("mission stalled")]
    assert [r.kind for r in stalls] == ["alarm"]
    assert stalls[0].time_s - entered >= 30.0 and stalls[0].time_s - over <= 30.0 + 2.0
    assert stalls[0].name == "mission stalled in transit"
    assert stalls[0].detail == (
        "descent refused: platform turning +18.0 deg/s (a descent needs 15 or less)"
    )
    w.run(lambda w: w.now >= entered + 100.0, max_s=101)
    assert len([r for r in w.records if r.name.startswith("mission stalled")]) == 1
    w.platform.turn_deg_s = 0.0
    w.run(lambda w: w.mission.phase is Phase.ALIGN, max_s=30)
    cleared = [r for r in w.records if r.kind == "cleared"]
    assert [(r.name, r.detail) for r in cleared] == [
        ("mission stalled in transit", "entered align")
    ]
    assert w.mission.alarms.active == {}


def test_every_phase_says_what_it_waits_for(world_factory: Factory) -> None:
    w = world_factory()
    assert w.mission.waiting_for == "the operator's start"
    w.operator("start")
    seen: dict[str, str] = {}
    while w.mission.phase is not Phase.DONE and w.now < 600:
        w.step()
        seen.setdefault(w.mission.phase.value, w.mission.waiting_for)
    assert w.mission.phase is Phase.DONE and w.mission.waiting_for == ""
    assert {p for p, why in seen.items() if not why} == {"done"}
    assert seen["runup"].startswith("the rotor run-up")
