"""Preflight checks, arming, interlock, run-up, take-off and the PX4 offboard switch."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from mission_world import Heli, Platform, World, make_config

from bridge.mission import (
    Arm,
    Mission,
    MissionConfig,
    MotorInterlock,
    OperatorAction,
    Phase,
    Record,
    RequestStreams,
    ReturnHome,
    SendSetPoint,
    SetMode,
    SurveyIn,
    Takeoff,
    VehicleHeartbeat,
    VehiclePosition,
    VehicleText,
)
from protocol.messages import Survey

Factory = Callable[..., Any]


def _until(phase: Phase) -> Callable[[Any], bool]:
    return lambda w: w.mission.phase is phase


def test_idle_until_start(world_factory: Factory) -> None:
    w = world_factory()
    for _ in range(100):
        w.step()
    assert w.mission.phase is Phase.IDLE and w.commands == []


def test_preflight_waits_for_rtk_float_or_better(world_factory: Factory) -> None:
    w = world_factory()
    w.platform_fix = lambda t: 4  # DGPS
    w.operator("start")
    for _ in range(200):
        w.step()
    assert w.mission.phase is Phase.PREFLIGHT
    waiting = [r.detail for r in w.records if r.name == "preflight waiting"]
    assert waiting[-1] == "platform GPS DGPS: no descent (RTK float or better needed)"
    assert w.mission.waiting_for == waiting[-1]
    w.platform_fix = lambda t: 6
    w.run(_until(Phase.SET_GUIDED), max_s=2)


def test_preflight_waits_for_rtk_fixed_when_configured(world_factory: Factory) -> None:
    w = world_factory(platform_min_fix=6)
    w.platform_fix = lambda t: 5  # RTK float
    w.operator("start")
    for _ in range(200):
        w.step()
    assert w.mission.phase is Phase.PREFLIGHT
    waiting = [r.detail for r in w.records if r.name == "preflight waiting"]
    assert waiting[-1] == "platform GPS RTK float: no descent (RTK fixed or better needed)"


def test_preflight_accepts_a_configured_fix(world_factory: Factory) -> None:
    w = world_factory(platform_min_fix=5)
    w.platform_fix = lambda t: 5
    w.operator("start")
    w.run(_until(Phase.SET_GUIDED), max_s=3)


def test_preflight_needs_the_matching_survey(world_factory: Factory) -> None:
    w = world_factory()
    w.mission.handle(SurveyIn(Survey(8, w.mission.guidance._offsets)), 0.0)
    w.operator("start")
    for _ in range(100):
        w.step()
    assert w.mission.phase is Phase.PREFLIGHT
    assert "survey not loaded or not matching" in w.records[-1].detail


def test_preflight_without_a_survey_names_the_command() -> None:
    w = World(Mission(make_config()), Platform(), Heli())  # no survey held
    w.operator("start")
    for _ in range(100):
        w.step()
    assert w.mission.phase is Phase.PREFLIGHT
    assert "deckhand survey --import FILE" in w.records[-1].detail


def test_preflight_needs_heartbeat_and_ekf(world_factory: Factory) -> None:
    w = world_factory()
    w.heartbeat_off = lambda t: True
    w.operator("start")
    for _ in range(100):
        w.step()
    assert w.mission.phase is Phase.PREFLIGHT
    detail = w.records[-1].detail
    assert "no vehicle heartbeat" in detail and "EKF not ready" in detail
    assert any(isinstance(c, RequestStreams) for c in w.commands)


def test_ardupilot_arms_with_interlock_low_then_raises_it(world_factory: Factory) -> None:
    w = world_factory()
    w.operator("start")
    w.run(_until(Phase.CLIMB_OUT), max_s=30)
    seq = [c for c in w.commands if isinstance(c, (SetMode, Arm, MotorInterlock, Takeoff))]
    kinds = [type(c).__name__ for c in seq]
    # the interlock is lowered first, in the preflight (ArduPilot's pre-arm checks only run
    # with it low), then GUIDED, arm, and the interlock raised
    assert kinds[:4] == ["MotorInterlock", "SetMode", "Arm", "MotorInterlock"]
    assert seq[0] == MotorInterlock(False) and seq[3] == MotorInterlock(True)
    assert isinstance(seq[4], Takeoff)
    runup = next(r for r in w.records if r.name == "runup")
    takeoff = next(r for r in w.records if r.name == "takeoff")
    assert takeoff.time_s - runup.time_s >= w.mission.cfg.runup_s
    assert seq[4].alt_m == 11.0 + 4.0 + 2.0 - 10.0  # deck + transit + hook - ground


def test_runup_text_ends_the_wait(world_factory: Factory) -> None:
    w = world_factory(runup_s=60.0)
    w.operator("start")
    w.run(_until(Phase.RUNUP), max_s=30)
    w.pending.append(VehicleText("RunUp Complete"))
    w.run(_until(Phase.TAKEOFF), max_s=1)
    assert "rotor run-up complete" in w.records[-1].detail


def test_arming_refused_fails_after_attempts(world_factory: Factory) -> None:
    w = world_factory(command_attempts=3)
    w.heli.refuse.add("arm")
    w.operator("start")
    w.run(_until(Phase.FAILED), max_s=30)
    assert sum(isinstance(c, Arm) for c in w.commands) == 3
    assert "arming refused" in w.names("alarm")[0] + w.records[-1].detail


def test_takeoff_refused_is_retried(world_factory: Factory) -> None:
    w = world_factory()
    w.heli.refuse.add("takeoff")
    w.operator("start")
    w.run(_until(Phase.TAKEOFF), max_s=30)
    for _ in range(60):
        w.step()
    assert w.mission.phase is Phase.TAKEOFF
    assert "takeoff refused" in w.names("alarm")  # every refusal is an alarm now
    w.heli.refuse.clear()
    w.run(_until(Phase.CLIMB_OUT), max_s=5)


def test_disarm_during_runup_rearms(world_factory: Factory) -> None:
    w = world_factory(runup_s=10.0)
    w.operator("start")
    w.run(_until(Phase.RUNUP), max_s=30)
    w.heli.armed = False
    w.run(_until(Phase.ARMING), max_s=3)
    w.run(_until(Phase.RUNUP), max_s=10)


def test_px4_streams_setpoints_before_and_in_offboard(world_factory: Factory) -> None:
    w = world_factory(flavor="px4")
    w.operator("start")
    w.run(_until(Phase.TRANSIT), max_s=60)
    first_sp = next(i for i, c in enumerate(w.commands) if isinstance(c, SendSetPoint))
    mode_i = next(i for i, c in enumerate(w.commands) if isinstance(c, SetMode))
    assert first_sp < mode_i
    prep = next(r for r in w.records if r.name == "offboard_prep")
    switch = next(r for r in w.records if r.name == "offboard")
    assert switch.time_s - prep.time_s >= w.mission.cfg.offboard_prestream_s
    # cut the platform link: the set-point stream (proof of life) must not stop
    w.targets_off = lambda t: True
    start = len(w.commands)
    for _ in range(100):
        w.step()
    assert sum(isinstance(c, SendSetPoint) for c in w.commands[start:]) >= 40


def test_pure_mission_without_world() -> None:
    """The machine itself: a start with nothing heard waits in preflight, asking for streams."""
    m = Mission(MissionConfig())
    out = m.step(0.0, [OperatorAction("start")])
    assert m.phase is Phase.PREFLIGHT
    assert any(isinstance(c, RequestStreams) for c in out)


def test_idle_asks_for_streams_once_the_helicopter_is_heard() -> None:
    """Telemetry before any start: nothing is sent to a vehicle not heard; its heartbeat brings
    the stream request (again every 5 s while no position comes, none while positions flow),
    and the mission stays idle."""

    def streams(out: list[Any]) -> int:
        return sum(isinstance(c, RequestStreams) for c in out)

    m = Mission(MissionConfig())
    assert [c for t in range(50) for c in m.tick(t * 0.1)] == []
    out = m.step(5.0, [VehicleHeartbeat(armed=False, mode="STABILIZE")])
    assert streams(out) == 1 and len(out) == 1
    assert streams([c for t in range(51, 100) for c in m.tick(t * 0.1)]) == 0
    assert streams(m.tick(10.0)) == 1  # no position yet: asked again
    quiet: list[Any] = []
    for k in range(1, 200):
        quiet += m.step(10.0 + k * 0.1, [VehiclePosition(52.0, 4.0, 10.0)])
    assert streams(quiet) == 0 and m.phase is Phase.IDLE


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"buckets": (5,)}, "buckets must be some of 1..4"),
        ({"flavor": "inav"}, "flavor must be ardupilot or px4"),
        ({"missing_action": "panic"}, "missing_action must be"),
        ({"target_stale_s": 0.0}, "target_stale_s must be positive"),
        ({"setpoint_period_s": 0.6}, "PX4 needs more than 2 Hz"),
        ({"target_missing_s": 0.2}, "target_missing_s must not be shorter"),
    ],
)
def test_bad_config_is_one_clear_error(kw: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MissionConfig(**kw)


def test_a_survey_of_the_wrong_size_is_refused() -> None:
    m = Mission(MissionConfig())
    out = m.handle(SurveyIn(Survey(3, ((0.0, 1.0),) * 3)), 0.0)
    assert [r.name for r in out if isinstance(r, Record)] == ["survey refused"]
    assert m.world.survey is None


def test_guided_refused_fails_on_the_ground(world_factory: Factory) -> None:
    w = world_factory(command_attempts=2)
    w.heli.refuse.add("mode")
    w.operator("start")
    w.run(_until(Phase.FAILED), max_s=30)
    assert "mode refused" in w.names("alarm") and not w.heli.armed  # an alarm now
    assert sum(isinstance(c, SetMode) for c in w.commands) == 2


def test_offboard_refused_returns_home(world_factory: Factory) -> None:
    w = world_factory(flavor="px4", command_attempts=2)
    w.heli.refuse.add("mode")
    w.operator("start")
    w.run(_until(Phase.DONE), max_s=120)
    assert "OFFBOARD refused" in w.names("alarm")
    states = w.states()
    assert states[states.index("offboard") :] == ["offboard", "returning", "done"]
    assert any(isinstance(c, ReturnHome) for c in w.commands)
