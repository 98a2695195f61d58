"""The failsafes: watchers run every tick, and the target-jump alarm from each TARGETS frame.

Each watcher holds one alarm per condition (``MissionContext.hold_alarm``: raised once,
cleared once when the condition ends) and fires its trigger; the table says what the trigger
does in each phase (near the deck: back to ALIGN; with targets missing: the configured hold,
return or landing).

- heartbeat lost / back (every phase after PREFLIGHT): while lost the mission waits;
- platform GPS below RTK fixed (every phase from PREFLIGHT): one ``platform GPS degraded``
  alarm that says what the fix allows (``checks.gps_refusal``), cleared when RTK fixed is back
  (in any phase);
- targets stale, targets missing (over a leg; cleared in any phase once targets are fresh
  again, ``clear_ended``, also after the mission ended); the descent gate (the hook's
  predicted error) near the deck, until the gripper acts;
- target jump: guidance's track gate rejected a frame (the first of an episode; cleared when
  the gate's episode ends, ``clear_target_jump``).
"""

from __future__ import annotations

from bridge.mission import state as st
from bridge.mission.checks import RTK_FIXED, fix_name, gps_alarm_detail, gps_refusal, hook_error
from bridge.mission.context import MissionContext
from bridge.mission.heights import freeze_anchor
from bridge.mission.phases import LEG_PHASES, LOW_PHASES, Phase
from bridge.mission.table import fire
from bridge.mission.triggers import Trigger

GPS_ALARM = "platform GPS degraded"
JUMP_ALARM = "target jump"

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
        ctx.hold_alarm("vehicle heartbeat lost", f"waiting in {ctx.phase.value}")
    elif ok and ctx.vehicle_lost:
        ctx.vehicle_lost = False
        ctx.note("vehicle heartbeat back", f"resuming {ctx.phase.value}")
        ctx.clear_alarm("vehicle heartbeat lost", "heartbeat back")
        fire(ctx, Trigger.HEARTBEAT_BACK, "realign after heartbeat loss")


def clear_ended(ctx: MissionContext, now: float) -> None:
    """Fresh targets end the stale and missing alarms, RTK fixed the platform GPS alarm, in
    any phase once started and the vehicle heard or not: a link back after the landing it
    caused leaves no alarm active on a done mission."""
    age = ctx.guidance.age_s(now)
    if age <= ctx.cfg.target_stale_s:
        _targets_fresh(ctx, age)
    status = ctx.world.status
    if status is not None and status.fix_type >= RTK_FIXED and GPS_ALARM in ctx.alarms.active:
        ctx.note("platform GPS recovered", fix_name(status.fix_type))
        ctx.clear_alarm(GPS_ALARM, f"{fix_name(status.fix_type)} again")


def watch_platform(ctx: MissionContext, now: float) -> None:
    watch_gps(ctx)
    cfg, age = ctx.cfg, ctx.guidance.age_s(now)
    if ctx.phase not in LEG_PHASES:
        return
    watch_descent(ctx)
    if age > cfg.target_missing_s:
        if not ctx.missing_handled:
            ctx.missing_handled = True
            ctx.hold_alarm("targets missing", f"{age:.1f} s: {cfg.missing_action}")
            fire(ctx, Trigger.TARGETS_MISSING, _MISSING_WHY[cfg.missing_action])
        return
    if age > cfg.target_stale_s:
        if not ctx.stale_alarmed:
            ctx.stale_alarmed = True
            freeze_anchor(ctx)
            ctx.hold_alarm("targets stale", f"{age:.2f} s old: no descent, climbing to safety")
        fire(ctx, Trigger.TARGETS_STALE, "targets stale")


def _targets_fresh(ctx: MissionContext, age: float) -> None:
    """Targets are fresh: the stale and missing alarms end (in whatever phase)."""
    if ctx.stale_alarmed:
        ctx.note("targets fresh again", f"{age:.2f} s old")
    for name in ("targets stale", "targets missing"):
        ctx.clear_alarm(name, f"targets fresh again, {age:.2f} s old")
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
    """One alarm while the platform's fix is below RTK fixed, saying what it allows."""
    status = ctx.world.status
    if status is None:
        return
    fix = status.fix_type
    held = ctx.alarms.active.get(GPS_ALARM)
    if fix >= RTK_FIXED:
        return  # cleared by ``clear_ended``
    detail = gps_alarm_detail(ctx, fix)
    if held is not None and held.detail != detail:
        ctx.note(GPS_ALARM, detail)  # the same alarm, a new cause
    ctx.hold_alarm(GPS_ALARM, detail)
    placing = ctx.phase in LOW_PHASES and ctx.gripper_sent_s is not None
    hard = fix < ctx.cfg.platform_min_fix  # RTK float's rule is the gate's: until the gripper
    if ctx.phase in LEG_PHASES and (hard or not placing) and gps_refusal(ctx):
        fire(ctx, Trigger.GPS_DEGRADED, "platform GPS degraded")


def target_jump(ctx: MissionContext, detail: str) -> None:
    """The first rejected frame of an episode: one alarm, and off the deck."""
    ctx.hold_alarm(JUMP_ALARM, detail)
    fire(ctx, Trigger.TARGET_JUMP, "targets disagree with the platform's track")


def clear_target_jump(ctx: MissionContext, note: str) -> None:
    """The gate's episode ended (agreeing again, or re-anchored): so does its alarm."""
    ctx.clear_alarm(JUMP_ALARM, note)
