"""Heights and set-points: where each phase wants the helicopter, and the hook's ramp.

The hook height above the deck is ramped towards the phase's goal at the configured vertical
speeds, and the ramp rate goes out as the vertical feed-forward. Over the platform the
set-point is guidance's prediction of the task's point; when targets are stale, in a hold and
on the way home it is an anchor (a fixed position) or the take-off point. Functions of the
``MissionContext``.
"""

from __future__ import annotations

import math
from dataclasses import replace

from bridge.guidance.setpoint import SetPoint
from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.mission.phases import LEG_PHASES, Phase
from protocol.geodesy import body_to_ned, local_offset, local_point, ned_to_body

#: The phases over the point in which the trim learns (``trimmed``).
TRIM_PHASES = frozenset({Phase.ALIGN, Phase.DESCEND, Phase.GRAB, Phase.RELEASE})


def deck(ctx: MissionContext) -> float:
    alt = st.deck_alt_m(ctx.cfg, ctx.world)
    return alt if alt is not None else (ctx.home.alt_m if ctx.home else 0.0)


def alt_for(ctx: MissionContext, hook_height_m: float) -> float:
    """The reference point's altitude (AMSL) with the hook this high above the deck."""
    return deck(ctx) + hook_height_m + ctx.cfg.guidance.hook_length_m


def return_alt(ctx: MissionContext) -> float:
    return alt_for(ctx, ctx.cfg.transit_height_m)


def takeoff_rel_alt_m(ctx: MissionContext) -> float:
    """Take off straight to the transit altitude (at least 2 m up)."""
    cfg = ctx.cfg
    alt = st.deck_alt_m(cfg, ctx.world)
    if alt is None or ctx.home is None:
        return cfg.transit_height_m + cfg.guidance.hook_length_m
    target = alt + cfg.transit_height_m + cfg.guidance.hook_length_m
    return max(target - ctx.home.alt_m, 2.0)


def hook_goal(ctx: MissionContext) -> float:
    leg = ctx.leg
    if ctx.phase in (Phase.DESCEND, Phase.GRAB, Phase.RELEASE) and leg is not None:
        return ctx.cfg.grab_height_m if leg.action == "grab" else ctx.cfg.release_height_m
    return ctx.cfg.transit_height_m


def ramp(ctx: MissionContext, now: float) -> None:
    """Move the hook's commanded height towards the phase's goal at the configured speeds."""
    dt = 0.0 if ctx.ramp_at is None else max(now - ctx.ramp_at, 0.0)
    ctx.ramp_at = now
    cfg = ctx.cfg
    diff = hook_goal(ctx) - ctx.hook_cmd_m
    if diff < 0:
        step = min(-diff, cfg.descend_speed_m_s * dt)
        ctx.hook_cmd_m -= step
        ctx.v_down_m_s = cfg.descend_speed_m_s if step < -diff else 0.0
    else:
        step = min(diff, cfg.climb_speed_m_s * dt)
        ctx.hook_cmd_m += step
        ctx.v_down_m_s = -cfg.climb_speed_m_s if step < diff else 0.0


def at_height(ctx: MissionContext) -> bool:
    """The ramp has reached its goal and the helicopter is there too."""
    pos = ctx.world.position
    goal = hook_goal(ctx)
    if pos is None or abs(ctx.hook_cmd_m - goal) > 1e-6:
        return False
    return abs(pos.alt_m - alt_for(ctx, goal)) <= ctx.cfg.alt_tolerance_m


def freeze_anchor(ctx: MissionContext) -> None:
    pos = ctx.world.position
    if pos is not None:
        ctx.anchor = (pos.lat_deg, pos.lon_deg)


def track_point(ctx: MissionContext) -> int | None:
    """The bucket point the helicopter follows: the task's, or in a climb the one left."""
    if ctx.phase is Phase.CLIMB and ctx.climb_point is not None:
        return ctx.climb_point
    leg = ctx.leg
    return leg.point if leg is not None else None


def _anchored(ctx: MissionContext, alt_m: float, yaw_deg: float = 0.0) -> SetPoint | None:
    if ctx.anchor is None:
        return None
    return SetPoint(ctx.now, ctx.anchor[0], ctx.anchor[1], alt_m, yaw_deg=yaw_deg)


def desired_setpoint(ctx: MissionContext, now: float) -> SetPoint | None:
    """The set-point the current phase wants now (None: send nothing)."""
    phase, point = ctx.phase, track_point(ctx)
    if phase in (Phase.OFFBOARD_PREP, Phase.OFFBOARD) and ctx.home is not None:
        return _anchored(ctx, ctx.home.alt_m + takeoff_rel_alt_m(ctx))
    if not ctx.airborne:
        return None
    if phase in LEG_PHASES and point is not None:
        g = ctx.guidance
        if g.age_s(now) <= ctx.cfg.target_stale_s and g.fix is not None:
            return trimmed(ctx, g.setpoint(point, ctx.hook_cmd_m, deck(ctx), now, ctx.v_down_m_s))
        return _anchored(ctx, return_alt(ctx))
    if phase is Phase.HOLD or phase in LEG_PHASES:
        return _anchored(ctx, max(return_alt(ctx), alt_for(ctx, ctx.hook_cmd_m)))
    if phase is Phase.RETURNING and ctx.home is not None and not ctx.autopilot_return:
        if ctx.climb_first:
            return _anchored(ctx, return_alt(ctx))
        home = ctx.home
        return SetPoint(now, home.lat_deg, home.lon_deg, return_alt(ctx))
    return None


# The trim: the error that stands still in the platform's frame, removed by guidance.
#
# On a steady turn the air's drag on the helicopter turns with it, and a position controller
# whose integrators hold north and east cannot hold a turning force without an error: the
# simulated helicopter trailed the 15 m circle's points by 0.26 m (mostly behind). (An
# acceleration feed-forward, which ArduPilot's GUIDED takes, removed only a fifth of it and
# made the line course worse: the turn rate's estimate lags at each reversal.) In the
# platform's frame (forward/right of its heading) that error stands still, so an integrator
# there removes it: over the point, while the platform turns (``trim_min_turn_deg_s`` or more),
# the set-point is moved against the error the helicopter shows (when within
# ``descent_abort_m``: not the approach), at ``trim_rate_1_s``, within ``trim_max_m``.
# Otherwise the trim bleeds off at the same rate: on a straight the autopilot's own integrators
# remove a steady error, and two integrators on one error would fight. The alignment checks
# still measure the helicopter against the untrimmed point.


def trimmed(ctx: MissionContext, sp: SetPoint) -> SetPoint:
    """``sp`` moved by the trim, after the trim has learned from the latest position."""
    cfg, leg, pos = ctx.cfg, ctx.leg, ctx.world.position
    dt = 0.0 if ctx.trim_at is None else min(max(ctx.now - ctx.trim_at, 0.0), 0.2)
    ctx.trim_at = ctx.now
    f, r = ctx.trim_m
    fix = ctx.guidance.fix
    turning = fix is not None and abs(fix.motion.turn_rate_deg_s) >= cfg.trim_min_turn_deg_s
    if turning and ctx.phase in TRIM_PHASES and leg is not None and pos is not None:
        p = ctx.guidance.predict(leg.point, ctx.world.position_s)
        en, ee = local_offset(p.lat_deg, p.lon_deg, pos.lat_deg, pos.lon_deg)
        ef, er = ned_to_body(en, ee, p.heading_deg)
        if math.hypot(ef, er) <= cfg.descent_abort_m:  # near the point, not approaching it
            f, r = f - cfg.trim_rate_1_s * dt * ef, r - cfg.trim_rate_1_s * dt * er
        size = math.hypot(f, r)
        if size > cfg.trim_max_m:
            f, r = f * cfg.trim_max_m / size, r * cfg.trim_max_m / size
    else:
        keep = max(1.0 - cfg.trim_rate_1_s * dt, 0.0)
        f, r = f * keep, r * keep
    ctx.trim_m = (f, r)
    if f == 0.0 and r == 0.0:
        return sp
    dn, de = body_to_ned(f, r, sp.yaw_deg)
    lat, lon = local_point(sp.lat_deg, sp.lon_deg, dn, de)
    return replace(sp, lat_deg=lat, lon_deg=lon)
