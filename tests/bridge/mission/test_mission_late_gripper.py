"""Gripper reports matched to their command: a grab reported after GRAB gave up is a grab.

On ArduPilot's heli SITL the turn gate took the mission out of GRAB 0.3 s after the grab
command, and the servo's "Gripper load grabbed" that followed was ignored: the helicopter
climbed away with the hook closed while the bridge believed it empty. Here the report comes
after the gripper timeout (or after a pause or a give-up) and must still put the bucket on the
hook, so the mission carries it to its place point.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from bridge.mission import GripperOutcome, Phase

Factory = Callable[..., Any]


def _late_world(factory: Factory, **kw: Any) -> Any:
    w = factory(gripper_timeout_s=1.0, **kw)
    w.heli.late_gripper, w.heli.late_by_s = 1, 1.5
    w.operator("start")
    return w


def _done(w: Any) -> None:
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=900)


def test_a_grab_reported_after_the_timeout_is_carried(world_factory: Factory) -> None:
    w = _late_world(world_factory)
    w.heli.ardupilot_text = True  # ArduPilot's own STATUSTEXT, through the text reading
    _done(w)
    assert "gripper report ignored" not in w.names()
    late = next(r for r in w.records if r.name == "late grab")
    assert "bucket 1 on the hook" in late.detail and "point 5" in late.detail
    states = w.states()
    i = states.index("grab")
    assert states[i + 1 : i + 4] == ["align", "climb", "transit"]  # no second grab of bucket 1
    rep = w.mission.report
    assert rep.delivered == [1, 2, 3, 4] and rep.grab_attempts == 4 and rep.skipped == []


def test_a_grab_reported_in_a_hold_resumes_by_carrying(world_factory: Factory) -> None:
    w = _late_world(world_factory)
    # the grab command goes once the hook has settled for the dwell: pause after it went
    w.run(lambda w: w.mission.phase is Phase.GRAB and w.mission.ctx.gripper_sent is not None)
    w.operator("pause")
    w.run(lambda w: "late grab" in w.names())
    assert w.mission.phase is Phase.HOLD
    leg = w.mission.leg
    assert leg is not None and (leg.bucket, leg.action) == (1, "release")
    w.operator("resume")
    w.run(lambda w: w.mission.phase is Phase.TRANSIT)
    _done(w)
    assert w.mission.report.delivered == [1, 2, 3, 4] and w.mission.report.grab_attempts == 4


def test_a_bucket_given_up_then_reported_grabbed_is_carried_after_all(
    world_factory: Factory,
) -> None:
    w = _late_world(world_factory, grab_retries=0)
    _done(w)
    rep = w.mission.report
    assert "bucket skipped" in w.names("alarm") and "late grab" in w.names("alarm")
    assert rep.skipped == [] and rep.delivered == [1, 2, 3, 4]
    assert rep.grab_attempts == 4


def test_a_late_acknowledgement_confirms_where_acks_are_the_outcome(
    world_factory: Factory,
) -> None:
    """PX4's payload deliverer answers DO_GRIPPER only once the gripper reports done."""
    w = _late_world(world_factory, flavor="px4", gripper_ack_confirms=True)
    w.heli.silent_gripper = 8
    _done(w)
    assert "late grab" in w.names("alarm")
    assert w.mission.report.delivered == [1, 2, 3, 4] and w.mission.report.grab_attempts == 4


def test_a_late_failure_and_a_report_without_a_command_change_nothing(
    world_factory: Factory,
) -> None:
    w = world_factory()
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.TRANSIT)
    w.pending.append(GripperOutcome("grab", True, "Gripper load grabbed"))
    w.step()
    ignored = next(r for r in w.records if r.name == "gripper report ignored")
    assert "no grab command sent" in ignored.detail
    leg = w.mission.leg
    assert leg is not None and leg.action == "grab"
    assert w.mission.phase is Phase.TRANSIT
