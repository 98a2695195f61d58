"""ARMING: arm, retrying; FAILED if refused to the end.

ArduPilot heli: with the motor interlock low (lowered again first after a disarm). A refusal
for a failed pre-arm check waits for the vehicle's pre-arm checks to pass again
(``bridge.mission.refusals``), up to ``arming_timeout_s`` in this phase; other refusals are
retried every ``command_retry_s``, ``command_attempts`` times.

``disarmed_early`` is the guard INTERLOCK, RUNUP and TAKEOFF share: a helicopter that disarms
before it is airborne goes back to ARMING.
"""

from __future__ import annotations

from bridge.mission import refusals
from bridge.mission.commands import Arm, MotorInterlock
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    if ctx.world.armed:
        return Trigger.ARMED, "armed"
    if ctx.since() > ctx.cfg.arming_timeout_s:
        return Trigger.REFUSED, refusals.why(ctx, "arming timed out", "arm")
    if ctx.ardupilot and not ctx.world.interlock_low:
        cmd = MotorInterlock(False)
        return (
            None
            if ctx.retry(cmd)
            else (Trigger.REFUSED, refusals.why(ctx, "interlock low", "interlock"))
        )
    if not refusals.prearm_ready(ctx):
        return None
    if not ctx.retry(Arm()):
        return Trigger.REFUSED, refusals.why(ctx, "arming refused", "arm")
    return None


def disarmed_early(ctx: MissionContext) -> Fire | None:
    if ctx.world.armed:
        return None
    ctx.note("vehicle disarmed", f"in {ctx.phase.value}: arming again")
    return Trigger.DISARMED, ""
