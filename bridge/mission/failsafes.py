"""The failsafes: watchers run every tick, and the target-jump alarm from each TARGETS frame.

Each watcher alarms once per episode (a latch in the context) and fires its trigger; the
table says what the trigger does in each phase (near the deck: back to ALIGN; with targets
missing: the configured hold, return or landing).

- heartbeat lost / back (every phase after PREFLIGHT): while lost the mission waits;
- platform GPS degraded, targets stale, targets missing (over a leg); the descent gate
  (the hook's predicted error) near the deck, until the gripper acts;
- target jump: guidance's track gate rejected a frame (the first of an episode).
"""

from __future__ import annotations

from bridge.mission import state as st
from bridge.mission.checks import hook_error
from bridge.mission.context import MissionContext
from bridge.mission.heights import freeze_anchor
from bridge.mission.phases import LEG_PHASES, LOW_PHASES, Phase
from bridge.mission.table import fire
from bridge.mission.triggers import Trigger

_MISSING_WHY = {
    "hold": "targets missing: waiting for the operator",
    "return": "targets missing",
    "land": "targets missing",
}


def watch_vehicle(ctx: MissionContext, now: float) -> None:
    ok = st.heartbeat_ok(ctx.cfg, ctx.world, now)
    if ctx.phase is Phase.PREFLIGHT:
        return
    if not ok and not ctx.vehicle_lost:
        ctx.vehicle_lost = True
        ctx.alarm("vehicle heartbeat lost", f"waiting in {ctx.phase.value}")
    elif ok and ctx.vehicle_lost:
        ctx.vehicle_lost = False
        ctx.note("vehicle heartbeat back", f"resuming {ctx.phase.value}")
        fire(ctx, Trigger.HEARTBEAT_BACK, "realign after heartbeat loss")


def watch_platform(ctx: MissionContext, now: float) -> None:
    if ctx.phase not in LEG_PHASES:
        return
    watch_gps(ctx)
    watch_descent(ctx)
    cfg, age = ctx.cfg, ctx.guidance.age_s(now)
    if age > cfg.target_missing_s:
        if not ctx.missing_handled:
            ctx.missing_handled = True
            ctx.alarm("targets missing", f"{age:.1f} s: {cfg.missing_action}")
            fire(ctx, Trigger.TARGETS_MISSING, _MISSING_WHY[cfg.missing_action])
        return
    if age > cfg.target_stale_s:
        if not ctx.stale_alarmed:
            ctx.stale_alarmed = True
            freeze_anchor(ctx)
            ctx.alarm("targets stale", f"{age:.2f} s old: no descent, climbing to safety")
        fire(ctx, Trigger.TARGETS_STALE, "targets stale")
        return
    if ctx.stale_alarmed:
        ctx.note("targets fresh again", f"{age:.2f} s old")
    ctx.stale_alarmed = ctx.missing_handled = False


def watch_descent(ctx: MissionContext) -> None:
    """Near the deck, until the gripper has been commanded, the descent gate must keep allowing
    the descent: otherwise climb back to ALIGN (one note per episode, with the reason)."""
    if ctx.phase not in LOW_PHASES or ctx.gripper_sent_s is not None:
        ctx.hook_error_noted = False
        return
    verdict = hook_error(ctx)
    if verdict.allowed:
        ctx.hook_error_noted = False
        return
    if not ctx.hook_error_noted:
        ctx.note("descent refused", f"{verdict.reason}: climbing to realign")
    ctx.hook_error_noted = True
    fire(ctx, Trigger.HOOK_ERROR, verdict.reason)


def watch_gps(ctx: MissionContext) -> None:
    good = st.platform_gps_ok(ctx.cfg, ctx.world)
    if not good and not ctx.gps_alarmed:
        ctx.gps_alarmed = True
        fix = ctx.world.status.fix_type if ctx.world.status else None
        ctx.alarm("platform GPS degraded", f"fix {fix}: no descent until it recovers")
    elif good and ctx.gps_alarmed:
        ctx.gps_alarmed = False
        ctx.note("platform GPS recovered")
    if not good:
        fire(ctx, Trigger.GPS_DEGRADED, "platform GPS degraded")


def target_jump(ctx: MissionContext, detail: str) -> None:
    """The first rejected frame of an episode: one alarm, and off the deck."""
    ctx.alarm("target jump", detail)
    fire(ctx, Trigger.TARGET_JUMP, "targets disagree with the platform's track")
