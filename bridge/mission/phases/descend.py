"""DESCEND: ramp the hook down to grab or release height; back to ALIGN if it drifts off."""

from __future__ import annotations

from bridge.mission.checks import lost_alignment
from bridge.mission.context import MissionContext
from bridge.mission.heights import at_height
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    leg = ctx.leg
    if lost_alignment(ctx):
        return Trigger.ALIGNMENT_LOST, "alignment lost"
    if leg is not None and at_height(ctx):
        low = Trigger.AT_GRAB_HEIGHT if leg.action == "grab" else Trigger.AT_RELEASE_HEIGHT
        return low, "at hook height"
    return None
