"""CLIMB: back up to transit height (over the point just worked), then the next leg or home."""

from __future__ import annotations

from bridge.mission.context import MissionContext
from bridge.mission.heights import at_height
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    if not at_height(ctx):
        return None
    if ctx.leg is None:
        return Trigger.LEGS_DONE, "all buckets done"
    return Trigger.AT_HEIGHT, "at transit height"
