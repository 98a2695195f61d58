"""SET_GUIDED (ArduPilot): switch to GUIDED before arming, retrying; FAILED if refused."""

from __future__ import annotations

from bridge.mission import refusals
from bridge.mission.checks import in_guided_mode
from bridge.mission.commands import SetMode
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    if in_guided_mode(ctx):
        return Trigger.MODE_SET, f"mode {ctx.world.mode}"
    if not ctx.retry(SetMode("guided")):
        return Trigger.REFUSED, refusals.why(ctx, "GUIDED mode refused", "mode")
    return None
