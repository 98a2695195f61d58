"""CLIMB_OUT: wait until the helicopter is within 0.5 m of its take-off height."""

from __future__ import annotations

from bridge.mission.context import MissionContext
from bridge.mission.heights import takeoff_rel_alt_m
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    pos, home = ctx.world.position, ctx.home
    if pos is None or home is None:
        return None
    if pos.alt_m >= home.alt_m + takeoff_rel_alt_m(ctx) - 0.5:
        return Trigger.AT_HEIGHT, "take-off height"
    return None
