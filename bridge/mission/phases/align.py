"""ALIGN: over the point within tolerance, at a small relative speed, at height, with descent
allowed, for the dwell time; then DESCEND. What it waits for is kept in ``ctx.waiting``."""

from __future__ import annotations

from bridge.mission.checks import alignment, descent_refusal
from bridge.mission.context import MissionContext
from bridge.mission.heights import at_height
from bridge.mission.triggers import Fire, Trigger


def waiting_for(ctx: MissionContext, a: tuple[float, float] | None) -> str:
    """What keeps ALIGN from counting its dwell ("" when nothing does)."""
    cfg = ctx.cfg
    if a is None:
        return "the helicopter's position and the platform's targets"
    refusal = descent_refusal(ctx, ctx.now)
    if refusal:
        return f"descent refused: {refusal}"
    if not at_height(ctx):
        return "transit height"
    if a[0] > cfg.align_tolerance_m:
        return f"alignment: {a[0]:.2f} m off the point (within {cfg.align_tolerance_m:.2f} m)"
    if a[1] > cfg.align_speed_tolerance_m_s:
        return (
            f"alignment: {a[1]:.2f} m/s against the point "
            f"(under {cfg.align_speed_tolerance_m_s:.2f} m/s)"
        )
    return ""


def tick(ctx: MissionContext) -> Fire | None:
    a = alignment(ctx)
    ctx.waiting = waiting_for(ctx, a)
    if ctx.waiting or a is None:
        ctx.align_since = None
    elif ctx.align_since is None:
        ctx.align_since = ctx.now
    elif ctx.now - ctx.align_since >= ctx.cfg.align_dwell_s:
        return Trigger.ALIGNED, f"aligned {a[0]:.2f} m, {a[1]:.2f} m/s"
    if not ctx.waiting:
        ctx.waiting = f"the align dwell ({ctx.cfg.align_dwell_s:.1f} s)"
    return None
