"""ALIGN: over the point within tolerance, at a small relative speed, at height, with descent
allowed, for the dwell time; then DESCEND."""

from __future__ import annotations

from bridge.mission.checks import alignment, descent_allowed
from bridge.mission.context import MissionContext
from bridge.mission.heights import at_height
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    cfg, a = ctx.cfg, alignment(ctx)
    ok = (
        a is not None
        and descent_allowed(ctx, ctx.now)
        and at_height(ctx)
        and a[0] <= cfg.align_tolerance_m
        and a[1] <= cfg.align_speed_tolerance_m_s
    )
    if not ok or a is None:
        ctx.align_since = None
    elif ctx.align_since is None:
        ctx.align_since = ctx.now
    elif ctx.now - ctx.align_since >= cfg.align_dwell_s:
        return Trigger.ALIGNED, f"aligned {a[0]:.2f} m, {a[1]:.2f} m/s"
    return None
