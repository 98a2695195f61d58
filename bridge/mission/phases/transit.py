"""TRANSIT: fly at transit height to the leg's (predicted) point until within capture range."""

from __future__ import annotations

from bridge.mission.checks import alignment, descent_allowed
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger


def enter(ctx: MissionContext) -> None:
    if ctx.hook_cmd_m <= 0.0:
        ctx.hook_cmd_m = ctx.cfg.transit_height_m


def tick(ctx: MissionContext) -> Fire | None:
    a = alignment(ctx)
    if a is not None and descent_allowed(ctx, ctx.now) and a[0] <= ctx.cfg.transit_capture_m:
        return Trigger.CAPTURED, f"{a[0]:.2f} m off"
    return None
