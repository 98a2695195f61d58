"""The questions several phases ask: may we descend (and if not, why), does the platform's
GPS allow it, is the platform turning, how far off the point are we, is the autopilot in the
mode we fly in."""

from __future__ import annotations

from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.modes import MISSION_MODES
from protocol.messages import FIX_NAMES

#: MAVLink GPS_FIX_TYPE_RTK_FIXED: the fix the mission flies with no GPS restriction.
RTK_FIXED = 6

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
    return not descent_refusal(ctx, now)


def descent_refusal(ctx: MissionContext, now: float) -> str:
    """What a descent waits for ("" when it may start): the reason phases and alarms give."""
    g = ctx.guidance
    if ctx.vehicle_lost:
        return "the vehicle's heartbeat"
    if g.age_s(now) > ctx.cfg.target_stale_s:
        return f"fresh targets ({min(g.age_s(now), 999.0):.1f} s old)"
    if g.disagreeing(now):
        return "targets that agree with the platform's track"
    gps = gps_refusal(ctx)
    if gps:
        return gps
    if turning(ctx):
        fix = ctx.guidance.fix
        rate = fix.motion.turn_rate_deg_s if fix else 0.0
        return f"the platform to straighten (turning {rate:+.1f} deg/s)"
    return ""


def fix_name(fix_type: int) -> str:
    return FIX_NAMES.get(fix_type, f"fix {fix_type}")


def predicted_error_m(ctx: MissionContext) -> float:
    """The hook's predicted error against the true point, as far as the platform's GPS goes.

    The seam for the predicted-hook-error gate (``bridge.guidance.gates``): until it gives its
    figure, this is the platform GPS's expected error for its fix, a quarter of the jump
    gate's position margin for that fix (``GateConfig.fix_margins_m`` are about four times a
    quality's white noise: RTK fixed 0, RTK float 0.25 m, DGPS 0.25 m, 3D 0.6 m).
    """
    status = ctx.world.status
    fix = status.fix_type if status is not None else None
    return ctx.guidance.gate.config.fix_margin_m(fix) / 4.0


def gps_refusal(ctx: MissionContext) -> str:
    """Why the platform's GPS allows no descent now ("" when it allows one).

    RTK fixed: no restriction. From ``platform_min_fix`` (RTK float) up: a descent while the
    predicted error is within ``float_max_error_m``. Below it (DGPS, 3D): no descent.
    """
    status, cfg = ctx.world.status, ctx.cfg
    if status is None:
        return "the platform's STATUS (GPS fix unknown)"
    fix = status.fix_type
    if fix >= RTK_FIXED:
        return ""
    if fix < cfg.platform_min_fix:
        return f"the platform's GPS (now {fix_name(fix)}: no descent)"
    err = predicted_error_m(ctx)
    if err <= cfg.float_max_error_m:
        return ""
    return (
        f"the platform's GPS (now {fix_name(fix)}: predicted error {err:.2f} m, "
        f"over {cfg.float_max_error_m:.2f} m)"
    )


def gps_alarm_detail(ctx: MissionContext, fix: int) -> str:
    """The cause the platform-GPS alarm gives for a fix below RTK fixed."""
    if fix < ctx.cfg.platform_min_fix:
        return f"{fix_name(fix)}: no descent"
    limit = ctx.cfg.float_max_error_m
    return f"{fix_name(fix)}: descents only while the predicted error is within {limit:.2f} m"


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
