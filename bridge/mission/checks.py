"""The questions several phases ask: may we descend (and if not, why), what error does the
hook's descent gate predict, how far off the point are we, is the autopilot in the mode we fly
in."""

from __future__ import annotations

import math

from bridge.guidance.hook_error import HookErrorVerdict
from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.modes import MISSION_MODES

#: The modes the legs are flown in, by flavour (from the one mode table, ``bridge.modes``).
GUIDED_MODE = {flavor: modes["guided"] for flavor, modes in MISSION_MODES.items()}
FOLLOW_MODE = {flavor: modes["follow"] for flavor, modes in MISSION_MODES.items()}


def hook_error(ctx: MissionContext) -> HookErrorVerdict:
    """The descent gate's verdict over the leg's point (``bridge.guidance.hook_error``): the
    latest fix's turn rate and the point's speed observed, the jump gate's residuals judged."""
    g, leg, gate = ctx.guidance, ctx.leg, ctx.hook_gate
    fix = g.fix
    if fix is not None and leg is not None:
        p = g.predict(leg.point, fix.fix_time_s)
        speed = math.hypot(p.v_north_m_s, p.v_east_m_s)
        gate.observe(fix.fix_time_s, fix.motion.turn_rate_deg_s, speed)
    return gate.verdict(g.gate.residuals)


def descent_refusal(ctx: MissionContext, now: float) -> str:
    """Why no descent may start or go on now ("" when one may): targets stale or disagreeing
    with the platform's track, platform GPS not good enough, the helicopter not heard, or the
    hook's predicted error over the descent gate's budget."""
    g, cfg = ctx.guidance, ctx.cfg
    age = g.age_s(now)
    if age > cfg.target_stale_s:
        return f"targets {age:.2f} s old"
    if g.disagreeing(now):
        return "targets disagree with the platform's track"
    if not st.platform_gps_ok(cfg, ctx.world):
        fix = ctx.world.status.fix_type if ctx.world.status else None
        return f"platform GPS fix {fix} below {cfg.platform_min_fix}"
    if ctx.vehicle_lost:
        return "vehicle heartbeat lost"
    return hook_error(ctx).reason


def descent_allowed(ctx: MissionContext, now: float) -> bool:
    """No reason to refuse a descent (``descent_refusal``)."""
    return not descent_refusal(ctx, now)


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
