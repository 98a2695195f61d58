"""The questions several phases ask: may we descend (and if not, why), what error does the
hook's descent gate predict, does the platform's GPS allow a descent, how far off the point are
we, is the autopilot in the mode we fly in."""

from __future__ import annotations

import math

from bridge.guidance.hook_error import HookErrorVerdict
from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.modes import MISSION_MODES
from protocol.messages import FIX_NAMES

#: The modes the legs are flown in, by flavour (from the one mode table, ``bridge.modes``).
GUIDED_MODE = {flavor: modes["guided"] for flavor, modes in MISSION_MODES.items()}
FOLLOW_MODE = {flavor: modes["follow"] for flavor, modes in MISSION_MODES.items()}
#: MAVLink GPS_FIX_TYPE_RTK_FIXED: the fix the mission flies with no GPS restriction.
RTK_FIXED = 6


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
    with the platform's track, the helicopter not heard, the platform's GPS not good enough
    (``gps_refusal``), or the hook's predicted error over the descent gate's budget."""
    g, cfg = ctx.guidance, ctx.cfg
    age = g.age_s(now)
    if age > cfg.target_stale_s:
        return f"targets {age:.2f} s old"
    if g.disagreeing(now):
        return "targets disagree with the platform's track"
    if ctx.vehicle_lost:
        return "vehicle heartbeat lost"
    return gps_refusal(ctx) or hook_error(ctx).reason


def fix_name(fix_type: int) -> str:
    return FIX_NAMES.get(fix_type, f"fix {fix_type}")


def gps_error_m(ctx: MissionContext) -> float:
    """The platform GPS's expected error for its fix, which the track's residuals do not show
    (a slowly wandering bias): a quarter of the jump gate's position margin for the fix
    (``GateConfig.fix_margins_m``: RTK fixed 0, RTK float 0.25 m)."""
    status = ctx.world.status
    fix = status.fix_type if status is not None else None
    return ctx.guidance.gate.config.fix_margin_m(fix) / 4.0


def gps_refusal(ctx: MissionContext) -> str:
    """Why the platform's GPS allows no descent now ("" when it allows one).

    RTK fixed: no restriction. From ``platform_min_fix`` (RTK float) up: a descent while the
    descent gate's predicted hook error plus the fix's own (``gps_error_m``) is within
    ``float_max_error_m``. Below it (DGPS, 3D): no descent.
    """
    status, cfg = ctx.world.status, ctx.cfg
    if status is None:
        return "platform GPS fix unknown (no STATUS)"
    fix = status.fix_type
    if fix >= RTK_FIXED:
        return ""
    if fix < cfg.platform_min_fix:
        return f"platform GPS {fix_name(fix)}: no descent"
    err = hook_error(ctx).error_m + gps_error_m(ctx)
    if err <= cfg.float_max_error_m:
        return ""
    return (
        f"platform GPS {fix_name(fix)}: predicted error {err:.2f} m "
        f"over {cfg.float_max_error_m:.2f} m"
    )


def gps_alarm_detail(ctx: MissionContext, fix: int) -> str:
    """The cause the platform-GPS alarm gives for a fix below RTK fixed."""
    if fix < ctx.cfg.platform_min_fix:
        return f"{fix_name(fix)}: no descent"
    limit = ctx.cfg.float_max_error_m
    return f"{fix_name(fix)}: descents only while the predicted error is within {limit:.2f} m"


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
