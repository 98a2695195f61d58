"""Gripper reports matched to the command that caused them, whatever the phase has become since.

A grab or a release is a command sent on entering GRAB or RELEASE (``sent``); its report comes
later: ArduPilot's servo gripper says "Gripper load grabbing" at once and "Gripper load
grabbed" once the servo has had its actuation time (``AP_Gripper_Servo``: "released" likewise;
the grabbing/releasing lines are not outcomes), PX4's payload deliverer answers DO_GRIPPER
with a COMMAND_ACK only when the gripper reports the action done (``gripper_ack_confirms``),
and deckhand's simulated helicopter says "Gripper: grabbed bucket N". A report is the outcome
of the newest command of its action sent at most ``gripper_report_window_s`` earlier, and of
nothing else (noted as ignored).

While the mission is still in the command's phase on the command's leg, the report is the
outcome that phase waits for (``cargo.on_outcome``). Once it has moved on (a turn gate, a stale
target or the gripper timeout took it out of GRAB, the operator paused or skipped), the report
is late but still true: a late grab means the bucket is on the hook, so the mission takes the
bucket's release leg again (``carry``), climbs and carries it to its place point
(``Trigger.LATE_GRAB``), instead of believing the hook empty. A late failure or a late release
changes nothing the mission believes (the failure was counted when the phase gave up; a
release the mission gave up on was counted as a drop) and is noted.
"""

from __future__ import annotations

from bridge.mission.context import GripperSent, MissionContext
from bridge.mission.events import CommandAck, GripperAction, GripperOutcome
from bridge.mission.phases import LEG_PHASES, Phase, cargo
from bridge.mission.triggers import Fire, Trigger

_PHASE: dict[GripperAction, Phase] = {"grab": Phase.GRAB, "release": Phase.RELEASE}


def _match(ctx: MissionContext, action: GripperAction) -> GripperSent | None:
    """The command a report of ``action`` answers, taken (a report answers one command)."""
    cmd = ctx.gripper_sent
    if cmd is None or cmd.action != action:
        return None
    if ctx.now - cmd.sent_s > ctx.cfg.gripper_report_window_s:
        return None
    ctx.gripper_sent = None
    return cmd


def on_report(ctx: MissionContext, outcome: GripperOutcome) -> Fire | None:
    """A gripper report: the outcome of its command, in time or late."""
    cmd = _match(ctx, outcome.action)
    if cmd is None:
        ctx.note("gripper report ignored", f"{outcome.action} in {ctx.phase.value}: no "
                 f"{outcome.action} command sent in the last "
                 f"{ctx.cfg.gripper_report_window_s:g} s")  # fmt: skip
        return None
    if _in_time(ctx, cmd):
        return cargo.on_outcome(ctx, outcome)
    return _late(ctx, cmd, outcome)


def on_ack(ctx: MissionContext, ack: CommandAck) -> Fire | None:
    """DO_GRIPPER's COMMAND_ACK. In the command's phase it is ``cargo.on_ack``'s; after it, an
    accepted one is a late outcome where acknowledgements confirm (PX4's payload deliverer)."""
    cmd = ctx.gripper_sent
    confirms = ack.accepted and ctx.cfg.gripper_ack_confirms
    if cmd is not None and _in_time(ctx, cmd):
        if confirms:
            ctx.gripper_sent = None  # this acknowledgement is the outcome
        return cargo.on_ack(ctx, ack)
    if cmd is None or not confirms:
        return None
    return on_report(ctx, GripperOutcome(cmd.action, True, "acknowledged"))


def _in_time(ctx: MissionContext, cmd: GripperSent) -> bool:
    """Still in the command's phase, on its leg: the phase waits for this outcome."""
    return ctx.phase is _PHASE[cmd.action] and ctx.leg_index == cmd.leg_index


def _late(ctx: MissionContext, cmd: GripperSent, outcome: GripperOutcome) -> Fire | None:
    when = f"{ctx.now - cmd.sent_s:.1f} s after its command, in {ctx.phase.value}"
    if not outcome.success or outcome.action == "release":
        ok = "done" if outcome.success else "failed"
        ctx.note("late gripper report", f"{outcome.action} of bucket {cmd.bucket} {ok} {when}"
                 f" ({outcome.detail})")  # fmt: skip
        return None
    ctx.late_grab = cmd
    return Trigger.LATE_GRAB, f"bucket {cmd.bucket} grabbed {when}"


def carry(ctx: MissionContext, why: str) -> None:
    """The late grab's bucket is on the hook: its release leg is the leg now (un-skipped)."""
    cmd, ctx.late_grab = ctx.late_grab, None
    if cmd is None:
        return
    release = cmd.leg_index + 1
    flying_legs = ctx.phase in LEG_PHASES or ctx.phase is Phase.HOLD
    then = f"carrying it to point {ctx.legs[release].point}" if flying_legs else (
        f"it stays on the hook in {ctx.phase.value}")  # fmt: skip
    ctx.alarm("late grab", f"bucket {cmd.bucket} on the hook ({why}): {then}")
    if cmd.bucket in ctx.report.skipped:
        ctx.report.skipped.remove(cmd.bucket)
    leg = ctx.leg
    ctx.climb_point = leg.point if leg is not None else ctx.legs[cmd.leg_index].point
    ctx.leg_index = release
