"""RETURNING: fly home at transit height (climbing first if low), then LANDING; or, after a
refused mode switch, wait for the autopilot's own return to land and disarm."""

from __future__ import annotations

from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.mission.heights import freeze_anchor, return_alt
from bridge.mission.triggers import Fire, Trigger


def enter(ctx: MissionContext) -> None:
    freeze_anchor(ctx)
    pos = ctx.world.position
    ctx.climb_first = pos is not None and pos.alt_m < return_alt(ctx) - 1.0


def tick(ctx: MissionContext) -> Fire | None:
    if ctx.autopilot_return:
        if not ctx.world.armed:
            return Trigger.LANDED, "landed by the autopilot's return"
        return None
    pos, home = ctx.world.position, ctx.home
    if pos is None or home is None:
        return None
    high = pos.alt_m >= return_alt(ctx) - ctx.cfg.alt_tolerance_m * 3
    if ctx.climb_first and high:
        ctx.climb_first = False
    dist = st.horizontal_m(home.lat_deg, home.lon_deg, pos.lat_deg, pos.lon_deg)
    if not ctx.climb_first and dist <= ctx.cfg.home_capture_m:
        return Trigger.HOME_REACHED, f"{dist:.2f} m from take-off point"
    return None
