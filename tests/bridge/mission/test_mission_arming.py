"""Arming a fresh ArduPilot heli unaided: interlock low first, the pre-arm checks awaited,
refusals alarmed with the autopilot's own reason and retried when its checks pass again."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sim_loop import SimRun

from bridge.mission import Arm, MotorInterlock, Phase, Record, SetMode, VehicleText

Factory = Callable[..., Any]


def _until(phase: Phase) -> Callable[[Any], bool]:
    return lambda w: w.mission.phase is phase


def _first(records: list[Record], name: str) -> Record:
    return next(r for r in records if r.name == name)


def test_preflight_waits_for_the_pre_arm_checks(world_factory: Factory) -> None:
    w = world_factory()
    w.heli.prearm_ok = lambda t: t >= 20.0
    w.operator("start")
    w.run(_until(Phase.ARMING), max_s=40)
    assert w.now >= 20.0
    waiting = [r.detail for r in w.records if r.name == "preflight waiting"]
    assert any("vehicle pre-arm checks not passing" in d for d in waiting)
    first_arm = next(i for i, c in enumerate(w.commands) if isinstance(c, Arm | SetMode))
    assert w.commands.index(MotorInterlock(False)) < first_arm


def test_a_pre_arm_refusal_is_alarmed_with_its_reason_and_waits_for_the_checks(
    world_factory: Factory,
) -> None:
    w = world_factory(command_attempts=1)
    ready_at = [1e9]  # the checks pass until the refusal, then fail until ready_at
    w.heli.prearm_ok = lambda t: "arm refused" not in w.names("alarm") or t >= ready_at[0]
    w.heli.refuse.add("arm")
    w.heli.refusal_text["arm"] = "Arm: Accels inconsistent"
    w.operator("start")
    w.run(lambda w: "arm refused" in w.names("alarm"), max_s=30)
    ready_at[0] = w.now + 15.0
    alarm = next(r for r in w.records if r.name == "arm refused")
    assert alarm.detail == "Arm: Accels inconsistent (MAV_RESULT 4)"
    arms = sum(isinstance(c, Arm) for c in w.commands)
    for _ in range(200):  # 10 s: the checks fail, so no arming is asked for
        w.step()
    assert sum(isinstance(c, Arm) for c in w.commands) == arms
    assert w.mission.phase is Phase.ARMING  # one attempt allowed, and not spent on this
    w.heli.refuse.clear()
    w.run(_until(Phase.INTERLOCK), max_s=10)
    assert w.now >= ready_at[0]


def test_a_refusal_to_the_end_fails_with_the_autopilot_s_reason(world_factory: Factory) -> None:
    w = world_factory(command_attempts=2)
    w.heli.prearm_ok = lambda t: True  # its checks pass, yet it will not arm
    w.heli.refuse.add("arm")
    w.heli.refusal_text["arm"] = "Arm: Throttle too high"
    w.operator("start")
    w.run(_until(Phase.FAILED), max_s=40)
    failed = _first(w.records, "mission failed")
    assert failed.detail == "arming refused: Arm: Throttle too high (MAV_RESULT 4)"
    assert sum(isinstance(c, Arm) for c in w.commands) == 2


def test_the_run_up_time_is_the_vehicle_s(world_factory: Factory) -> None:
    w = world_factory(runup_s=30.0)
    w.heli.runup_param_s = 4.0
    w.operator("start")
    w.run(_until(Phase.CLIMB_OUT), max_s=60)
    runup, takeoff = _first(w.records, "runup"), _first(w.records, "takeoff")
    assert 6.0 <= takeoff.time_s - runup.time_s < 7.0  # 4 s read + 2 s margin, not 30 s
    assert "run-up time not read" not in w.names("alarm")


def test_a_run_up_time_not_read_is_the_configured_one_with_an_alarm(
    world_factory: Factory,
) -> None:
    w = world_factory(runup_s=5.0)
    w.heli.runup_param_s = None
    w.operator("start")
    w.run(_until(Phase.CLIMB_OUT), max_s=60)
    runup, takeoff = _first(w.records, "runup"), _first(w.records, "takeoff")
    assert takeoff.time_s - runup.time_s >= 5.0
    assert _first(w.records, "run-up time not read").kind == "alarm"


def test_a_fresh_simulated_heli_is_armed_unaided() -> None:
    """deckhand's simulator boots as ArduPilot's heli SITL does: interlock engaged, then 10 s
    of "Accels inconsistent" once lowered. The mission lowers it and waits; no refusal."""
    run = SimRun(flavor="ardupilot", heli_params={"SIM_GPS_DELAY": 2.0})
    run.start()
    run.run_until(Phase.CLIMB_OUT, max_s=120)
    assert run.mission.phase is Phase.CLIMB_OUT, run.records[-5:]
    lowered = _first(run.records, "motor interlock low")
    arming = _first(run.records, "arming")
    assert arming.time_s - lowered.time_s >= run.heli.params["SIM_ARM_SETTLE"]
    assert not [r for r in run.records if r.name.endswith("refused")]
    texts = run.heli.statustexts
    assert texts.index("Motor interlock disabled") < texts.index("Arming motors")
    assert _first(run.records, "run-up").detail == "H_RSC_RUNUP_TIME 10 s + 2 s margin"


def test_an_interlock_engaged_again_by_the_vehicle_is_lowered_again(
    world_factory: Factory,
) -> None:
    """ArduPilot's SITL sets the interlock from its RC8 a second after boot, over a lowering
    it already acknowledged ("RC8: MotorInterlock MIDDLE"): the preflight lowers it again."""
    w = world_factory()
    w.operator("start")
    w.run(lambda w: "motor interlock low" in w.names("info"), max_s=5)
    w.pending.append(VehicleText("RC8: MotorInterlock MIDDLE"))
    w.run(_until(Phase.INTERLOCK), max_s=10)
    assert w.names("info").count("motor interlock low") == 2
    lowered = [i for i, c in enumerate(w.commands) if c == MotorInterlock(False)]
    arm = next(i for i, c in enumerate(w.commands) if isinstance(c, Arm))
    assert len(lowered) == 2 and lowered[1] < arm
