"""INTERLOCK (ArduPilot heli): raise the motor interlock (MAV_CMD_DO_AUX_FUNCTION 32) until
it is acknowledged; FAILED if refused."""

from __future__ import annotations

from bridge.mission import refusals
from bridge.mission.commands import MotorInterlock
from bridge.mission.context import MissionContext
from bridge.mission.phases.arming import disarmed_early
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    fire = disarmed_early(ctx)
    if fire is not None:
        return fire
    if not ctx.retry(MotorInterlock(True)):
        return Trigger.REFUSED, refusals.why(ctx, "motor interlock refused", "interlock")
    return None


def raised(ctx: MissionContext, why: str) -> None:
    """The interlock's acknowledgement: the run-up starts, not yet announced."""
    ctx.runup_done = False
