"""ARMING: arm (ArduPilot heli: with the motor interlock low), retrying; FAILED if refused.

``disarmed_early`` is the guard INTERLOCK, RUNUP and TAKEOFF share: a helicopter that disarms
before it is airborne goes back to ARMING.
"""

from __future__ import annotations

from bridge.mission.commands import Arm, MotorInterlock
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    if ctx.world.armed:
        return Trigger.ARMED, "armed"
    cmds = (MotorInterlock(False), Arm()) if ctx.ardupilot else (Arm(),)
    if not ctx.retry(*cmds):
        return Trigger.REFUSED, "arming refused"
    return None


def disarmed_early(ctx: MissionContext) -> Fire | None:
    if ctx.world.armed:
        return None
    ctx.note("vehicle disarmed", f"in {ctx.phase.value}: arming again")
    return Trigger.DISARMED, ""
