"""TRANSIT: fly at transit height to the leg's (predicted) point until within capture range."""

from __future__ import annotations

from bridge.mission.checks import alignment, descent_refusal
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger


def enter(ctx: MissionContext) -> None:
    if ctx.hook_cmd_m <= 0.0:
        ctx.hook_cmd_m = ctx.cfg.transit_height_m


def tick(ctx: MissionContext) -> Fire | None:
    a = alignment(ctx)
    refusal = descent_refusal(ctx, ctx.now)
    cap = ctx.cfg.transit_capture_m
    if a is None:
        ctx.waiting = "the helicopter's position and the platform's targets"
    elif refusal:
        ctx.waiting = f"descent refused: {refusal}"
    elif a[0] > cap:
        ctx.waiting = f"capture: {a[0]:.1f} m off the point (within {cap:.1f} m)"
    else:
        return Trigger.CAPTURED, f"{a[0]:.2f} m off"
    return None
