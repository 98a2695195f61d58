"""The questions several phases ask: may we descend, is the platform turning, how far off
the point are we, is the autopilot in the mode we fly in."""

from __future__ import annotations

from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.modes import MISSION_MODES

#: The modes the legs are flown in, by flavour (from the one mode table, ``bridge.modes``).
GUIDED_MODE = {flavor: modes["guided"] for flavor, modes in MISSION_MODES.items()}
FOLLOW_MODE = {flavor: modes["follow"] for flavor, modes in MISSION_MODES.items()}


def turning(ctx: MissionContext) -> bool:
    """The platform turns faster than a descent allows."""
    limit, fix = ctx.cfg.max_descent_turn_deg_s, ctx.guidance.fix
    return limit is not None and fix is not None and abs(fix.motion.turn_rate_deg_s) > limit


def descent_allowed(ctx: MissionContext, now: float) -> bool:
    """Targets fresh and agreeing with the platform's track, platform GPS good enough, not
    turning hard, and the helicopter heard."""
    g = ctx.guidance
    fresh = g.age_s(now) <= ctx.cfg.target_stale_s and not g.disagreeing(now)
    gps = st.platform_gps_ok(ctx.cfg, ctx.world)
    return fresh and gps and not turning(ctx) and not ctx.vehicle_lost


def alignment(ctx: MissionContext) -> tuple[float, float] | None:
    """(distance, relative speed) to the leg's point, or None when it cannot be known."""
    pos, leg = ctx.world.position, ctx.leg
    if pos is None or leg is None or ctx.guidance.fix is None:
        return None
    return st.alignment(ctx.guidance, leg.point, pos, ctx.world.position_s)


def lost_alignment(ctx: MissionContext) -> bool:
    """Drifted past ``descent_abort_m`` while low (noted)."""
    a = alignment(ctx)
    if a is None or a[0] <= ctx.cfg.descent_abort_m:
        return False
    ctx.note("alignment lost", f"{a[0]:.2f} m off: climbing to realign")
    return True


def in_guided_mode(ctx: MissionContext) -> bool:
    return ctx.world.mode.strip().upper() == GUIDED_MODE[ctx.cfg.flavor]


def in_flight_mode(ctx: MissionContext) -> bool:
    """In the mode the legs are flown in: GUIDED/OFFBOARD, or the follow mode."""
    if not ctx.follow:
        return in_guided_mode(ctx)
    return ctx.world.mode.strip().upper() == FOLLOW_MODE[ctx.cfg.flavor]
