"""LANDING: send LAND until acknowledged (one alarm while it is not, starting over), then
wait for the disarm."""

from __future__ import annotations

from bridge.mission.commands import Land
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger

NOT_ACKED = "landing not acknowledged"


def enter(ctx: MissionContext) -> None:
    ctx.land_acked = False


def tick(ctx: MissionContext) -> Fire | None:
    if not ctx.world.armed and ctx.since() > 0.0:
        ctx.clear_alarm(NOT_ACKED, "landed and disarmed")
        return Trigger.LANDED, "landed and disarmed"
    if ctx.land_acked:
        return None  # accepted: the autopilot is landing; wait for the disarm
    if not ctx.retry(Land()):
        ctx.hold_alarm(NOT_ACKED, "sending LAND again")
        ctx.tries = 0
    return None


def acked(ctx: MissionContext, why: str) -> None:
    ctx.land_acked = True
    ctx.clear_alarm(NOT_ACKED, "LAND acknowledged")
