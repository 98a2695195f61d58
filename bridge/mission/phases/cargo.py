"""GRAB and RELEASE: settle over the point, send the gripper command, wait for its outcome.

The gripper acts only once the hook has been within ``place_tolerance_m`` of the point (at a
relative speed within ``align_speed_tolerance_m_s``, at the hook's height) for
``place_dwell_s``, without a break. Not settled within ``place_timeout_s``, or drifted past
``descent_abort_m`` before the command, the helicopter climbs back to ALIGN and tries again
(``Trigger.REALIGN``): the gripper never opens off the point. (ArduPilot's payload place holds
a steady hover, ``PKG_RELEASE_HOLD``, before its release, for the same reason.)

After the command: a success climbs to the next leg. A failed grab is retried from ALIGN until
the attempts run out, then the bucket is skipped; a failed release drops the bucket (it is not
tried again). Drifting off the point or no report within ``gripper_timeout_s`` counts as a
failure.
"""

from __future__ import annotations

from bridge.mission.checks import alignment, lost_alignment
from bridge.mission.commands import Gripper
from bridge.mission.context import MissionContext
from bridge.mission.events import CommandAck, GripperAction, GripperOutcome
from bridge.mission.heights import at_height
from bridge.mission.phases import Leg, Phase
from bridge.mission.triggers import Fire, Trigger

_ACTION: dict[Phase, GripperAction] = {Phase.GRAB: "grab", Phase.RELEASE: "release"}


def enter(ctx: MissionContext) -> None:
    """GRAB or RELEASE entered: nothing sent yet, the dwell not begun."""
    ctx.cargo_since = None
    ctx.gripper_sent_s = None


def _send(ctx: MissionContext) -> None:
    """The dwell is complete: the gripper command, counted."""
    leg = ctx.leg
    ctx.gripper_sent_s = ctx.now
    ctx.waiting = "the gripper's report"
    if ctx.phase is Phase.RELEASE:
        ctx.report.place_attempts += 1
        ctx.out.append(Gripper(False))
        ctx.sent_gripper("release")
        return
    if leg is not None:
        ctx.report.grab_attempts += 1
        ctx.attempts[leg.bucket] = ctx.attempts.get(leg.bucket, 0) + 1
    ctx.out.append(Gripper(True))
    ctx.sent_gripper("grab")


def settle(ctx: MissionContext) -> Fire | None:
    """Before the command: the hook within the place tolerance for the dwell, or realign."""
    cfg, a = ctx.cfg, alignment(ctx)
    inside = (
        a is not None
        and a[0] <= cfg.place_tolerance_m
        and a[1] <= cfg.align_speed_tolerance_m_s
        and at_height(ctx)
    )
    if not inside or a is None:
        ctx.cargo_since = None
        off = f"{a[0]:.2f} m, {a[1]:.2f} m/s off the point" if a is not None else "not known"
        if a is None or a[0] > cfg.descent_abort_m or ctx.since() >= cfg.place_timeout_s:
            why = f"hook {off} (place tolerance {cfg.place_tolerance_m:.2f} m)"
            ctx.note("not settled", f"{why}: gripper not opened, climbing to realign")
            return Trigger.REALIGN, why
        ctx.waiting = f"the hook within {cfg.place_tolerance_m:.2f} m: {off}"
        return None
    if ctx.cargo_since is None:
        ctx.cargo_since = ctx.now
    if ctx.now - ctx.cargo_since < cfg.place_dwell_s:
        ctx.waiting = f"the place dwell ({cfg.place_dwell_s:.1f} s), {a[0]:.2f} m off"
        return None
    _send(ctx)
    return None


def tick(ctx: MissionContext) -> Fire | None:
    if ctx.gripper_sent_s is None:
        return settle(ctx)
    if lost_alignment(ctx):
        return failed(ctx, "alignment lost")
    if ctx.now - ctx.gripper_sent_s >= ctx.cfg.gripper_timeout_s:
        return failed(ctx, "no gripper report")
    return None


def failed(ctx: MissionContext, why: str) -> Fire | None:
    """A failed grab or release (alarmed): retry, give the bucket up, or drop it."""
    leg = ctx.leg
    if leg is None:
        return None
    if ctx.phase is Phase.RELEASE:
        ctx.alarm("release failed", f"bucket {leg.bucket} at point {leg.point}: {why}")
        return Trigger.RELEASE_FAILED, "release failed"
    tries = ctx.attempts.get(leg.bucket, 0)
    if tries < ctx.cfg.grab_attempts:
        ctx.alarm("grab failed", f"bucket {leg.bucket} try {tries}: {why}; retrying")
        return Trigger.GRAB_RETRY, "retry grab"
    ctx.alarm("bucket skipped", f"bucket {leg.bucket} after {tries} failed grabs: {why}")
    return Trigger.GRAB_GIVE_UP, "bucket skipped"


def on_outcome(ctx: MissionContext, outcome: GripperOutcome) -> Fire | None:
    """A gripper report: the one this phase waits for, or noted as ignored."""
    sent = ctx.gripper_sent_s is not None
    if ctx.leg is None or outcome.action != _ACTION.get(ctx.phase) or not sent:
        ctx.note("gripper report ignored", f"{outcome.action} in {ctx.phase.value}")
        return None
    if not outcome.success:
        return failed(ctx, outcome.detail or "failed")
    return Trigger.GRIPPER_OK, f"{outcome.action} done"


def on_ack(ctx: MissionContext, ack: CommandAck) -> Fire | None:
    """DO_GRIPPER's acknowledgement: a refusal is a failure; with ``gripper_ack_confirms`` an
    acceptance is the outcome. Outside GRAB and RELEASE it is a late answer, nothing to do."""
    action = _ACTION.get(ctx.phase)
    if action is None or ctx.gripper_sent_s is None:
        return None
    if not ack.accepted:
        return failed(ctx, f"gripper refused {ack.detail}".strip())
    if ctx.cfg.gripper_ack_confirms:
        return on_outcome(ctx, GripperOutcome(action, True, "acknowledged"))
    return None


def _leg(ctx: MissionContext) -> Leg:
    leg = ctx.leg
    assert leg is not None, "a cargo transition without a leg"
    return leg


def next_leg(ctx: MissionContext, legs: int = 1) -> None:
    """Move past ``legs`` legs, climbing over the point just worked."""
    leg = ctx.leg
    if leg is not None:
        ctx.climb_point = leg.point
    ctx.leg_index += legs


def done(ctx: MissionContext, why: str) -> None:
    """The grab or release worked."""
    leg, action = _leg(ctx), _ACTION[ctx.phase]
    ctx.note(f"{action} ok", f"bucket {leg.bucket} at point {leg.point}")
    if action == "release":
        ctx.report.delivered.append(leg.bucket)
    next_leg(ctx)


def dropped(ctx: MissionContext, why: str) -> None:
    ctx.report.dropped.append(_leg(ctx).bucket)
    next_leg(ctx)


def given_up(ctx: MissionContext, why: str) -> None:
    ctx.report.skipped.append(_leg(ctx).bucket)
    next_leg(ctx, 2)


def skipped_by_operator(ctx: MissionContext, why: str) -> None:
    leg = _leg(ctx)
    ctx.report.skipped.append(leg.bucket)
    ctx.alarm("bucket skipped", f"bucket {leg.bucket} by the operator")
    next_leg(ctx, 2)
