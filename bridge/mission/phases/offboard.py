"""OFFBOARD: switch to the mode the legs are flown in (OFFBOARD/GUIDED, or the autopilot's
follow mode), retrying; if refused, the autopilot's own return to launch."""

from __future__ import annotations

from bridge.mission.checks import FOLLOW_MODE, in_flight_mode
from bridge.mission.commands import ReturnHome, SetMode
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger


def mode_name(ctx: MissionContext) -> str:
    return FOLLOW_MODE[ctx.cfg.flavor] if ctx.follow else "OFFBOARD"


def tick(ctx: MissionContext) -> Fire | None:
    if in_flight_mode(ctx):
        return Trigger.MODE_SET, f"mode {ctx.world.mode}"
    if not ctx.retry(SetMode("follow" if ctx.follow else "guided")):
        return Trigger.REFUSED, f"{mode_name(ctx)} refused"
    return None


def autopilot_return(ctx: MissionContext, why: str) -> None:
    """The mode was refused: RETURNING is flown by the autopilot's RTL, not by set-points."""
    ctx.alarm(f"{mode_name(ctx)} refused", "the autopilot's own return to launch")
    ctx.autopilot_return = True
    ctx.out.append(ReturnHome())
