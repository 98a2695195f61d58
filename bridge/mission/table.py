"""The mission's transition table: (phase, trigger) -> next phase and the actions on the way.

Reading ``build_table`` is reading the mission. ``fire(ctx, trigger, why)`` applies one row:
its actions run in the phase being left, then ``go`` records the state change and runs the
entry action of the phase entered (``ENTRY``). A row's target ``"stay"`` says the trigger is
expected in that phase and changes nothing more than its actions; ``"back"`` is HOLD's resume.
A trigger with no row in the current phase is not dropped: it is recorded as an ``info`` note
(``unexpected <trigger>``). Each phase's guard is its ``tick`` (``TICK``), in the module of
``bridge.mission.phases`` named after it; the guard returns the trigger to fire.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

from bridge.mission import gripper_reports, waiting
from bridge.mission.config import MissionConfig
from bridge.mission.context import MissionContext
from bridge.mission.phases import (
    FINAL_PHASES,
    GROUND_PHASES,
    LEG_PHASES,
    LOW_PHASES,
    Phase,
    align,
    arming,
    cargo,
    climb,
    climb_out,
    descend,
    final,
    hold,
    interlock,
    landing,
    offboard,
    offboard_prep,
    preflight,
    returning,
    runup,
    set_guided,
    takeoff,
    transit,
)
from bridge.mission.triggers import Action, Fire, Target, Transition, Trigger

Table = Mapping[tuple[Phase, Trigger], Transition]

#: The phases a mission runs in (not waiting for its start, not ended).
ACTIVE_PHASES = frozenset(Phase) - FINAL_PHASES - {Phase.IDLE}
#: Airborne phases (an abort flies home from these).
FLYING_PHASES = ACTIVE_PHASES - GROUND_PHASES - {Phase.RETURNING, Phase.LANDING}

#: Each phase's guard: what it sends and which trigger (if any) it fires, once per tick.
TICK: Mapping[Phase, Callable[[MissionContext], Fire | None]] = {
    Phase.PREFLIGHT: preflight.tick,
    Phase.SET_GUIDED: set_guided.tick,
    Phase.ARMING: arming.tick,
    Phase.INTERLOCK: interlock.tick,
    Phase.RUNUP: runup.tick,
    Phase.TAKEOFF: takeoff.tick,
    Phase.CLIMB_OUT: climb_out.tick,
    Phase.OFFBOARD_PREP: offboard_prep.tick,
    Phase.OFFBOARD: offboard.tick,
    Phase.TRANSIT: transit.tick,
    Phase.ALIGN: align.tick,
    Phase.DESCEND: descend.tick,
    Phase.GRAB: cargo.tick,
    Phase.RELEASE: cargo.tick,
    Phase.CLIMB: climb.tick,
    Phase.RETURNING: returning.tick,
    Phase.LANDING: landing.tick,
}

#: Each phase's entry action.
ENTRY: Mapping[Phase, Callable[[MissionContext], None]] = {
    Phase.RUNUP: runup.enter,
    Phase.OFFBOARD_PREP: offboard_prep.enter,
    Phase.TRANSIT: transit.enter,
    Phase.GRAB: cargo.enter,
    Phase.RELEASE: cargo.enter,
    Phase.HOLD: hold.enter,
    Phase.RETURNING: returning.enter,
    Phase.LANDING: landing.enter,
    Phase.DONE: final.enter_done,
}

#: Phases whose state record names the leg's bucket and point.
_LEGGED = LEG_PHASES


def build_table(cfg: MissionConfig) -> dict[tuple[Phase, Trigger], Transition]:
    """The table for one configuration (the flavor, control and missing_action choose rows)."""
    ardupilot, follow = cfg.flavor == "ardupilot", cfg.control == "follow"
    t: dict[tuple[Phase, Trigger], Transition] = {}

    def row(phases: Iterable[Phase], trigger: Trigger, to: Target, *actions: Action) -> None:
        for p in phases:
            assert (p, trigger) not in t, f"two rows for {p.value} on {trigger.value}"
            t[(p, trigger)] = Transition(to, actions)

    def low_to_align(phases: Iterable[Phase], trigger: Trigger) -> None:
        """Near the deck: climb back to ALIGN; elsewhere expected, nothing to do."""
        for p in phases:
            row([p], trigger, Phase.ALIGN if p in LOW_PHASES else "stay")

    # --- the ground and the take-off
    row([Phase.IDLE], Trigger.START, Phase.PREFLIGHT, preflight.started)
    after_checks = Phase.SET_GUIDED if ardupilot else Phase.ARMING
    row([Phase.PREFLIGHT], Trigger.CHECKS_PASSED, after_checks, preflight.passed)
    row([Phase.SET_GUIDED], Trigger.MODE_SET, Phase.ARMING)
    row(
        [Phase.PREFLIGHT, Phase.SET_GUIDED, Phase.ARMING, Phase.INTERLOCK],
        Trigger.REFUSED,
        Phase.FAILED,
        final.fail,
    )
    row([Phase.ARMING], Trigger.ARMED, Phase.INTERLOCK if ardupilot else Phase.TAKEOFF)
    row([Phase.INTERLOCK, Phase.RUNUP, Phase.TAKEOFF], Trigger.DISARMED, Phase.ARMING)
    row([Phase.RUNUP], Trigger.RUNUP_DONE, Phase.TAKEOFF)
    row([Phase.TAKEOFF], Trigger.REFUSED, Phase.ABORTED, final.disarm)
    row(
        [Phase.CLIMB_OUT],
        Trigger.AT_HEIGHT,
        Phase.TRANSIT if ardupilot and not follow else Phase.OFFBOARD_PREP,
    )
    row([Phase.OFFBOARD_PREP], Trigger.PRESTREAMED, Phase.OFFBOARD)
    row([Phase.OFFBOARD], Trigger.MODE_SET, Phase.TRANSIT)
    row([Phase.OFFBOARD], Trigger.REFUSED, Phase.RETURNING, offboard.autopilot_return)
    # --- acknowledgements: expected in every phase (a late answer to a retried command)
    for p in Phase:
        raised = (Phase.RUNUP, interlock.raised) if p is Phase.INTERLOCK else ("stay",)
        row([p], Trigger.INTERLOCK_RAISED, *raised)
        lifted = (Phase.CLIMB_OUT, takeoff.lift_off) if p is Phase.TAKEOFF else ("stay",)
        row([p], Trigger.TAKEOFF_ACCEPTED, *lifted)
        row([p], Trigger.LAND_ACCEPTED, "stay", *((landing.acked,) if p is Phase.LANDING else ()))
    # --- the legs
    row([Phase.TRANSIT], Trigger.CAPTURED, Phase.ALIGN)
    row([Phase.ALIGN], Trigger.ALIGNED, Phase.DESCEND)
    row([Phase.DESCEND], Trigger.ALIGNMENT_LOST, Phase.ALIGN)
    row([Phase.DESCEND], Trigger.AT_GRAB_HEIGHT, Phase.GRAB)
    row([Phase.DESCEND], Trigger.AT_RELEASE_HEIGHT, Phase.RELEASE)
    row([Phase.GRAB, Phase.RELEASE], Trigger.GRIPPER_OK, Phase.CLIMB, cargo.done)
    row([Phase.GRAB, Phase.RELEASE], Trigger.REALIGN, Phase.ALIGN)
    row([Phase.GRAB], Trigger.GRAB_RETRY, Phase.ALIGN)
    row([Phase.GRAB], Trigger.GRAB_GIVE_UP, Phase.CLIMB, cargo.given_up)
    row([Phase.RELEASE], Trigger.RELEASE_FAILED, Phase.CLIMB, cargo.dropped)
    row([Phase.CLIMB], Trigger.AT_HEIGHT, Phase.TRANSIT)
    # a grab reported after its phase gave up (bridge.mission.gripper_reports): carry the bucket
    carry = gripper_reports.carry
    row(LEG_PHASES - {Phase.CLIMB}, Trigger.LATE_GRAB, Phase.CLIMB, carry)
    row([Phase.CLIMB], Trigger.LATE_GRAB, "stay", carry)
    row([Phase.HOLD], Trigger.LATE_GRAB, "stay", carry, hold.skip_while_holding)
    row(ACTIVE_PHASES - LEG_PHASES - {Phase.HOLD}, Trigger.LATE_GRAB, "stay", carry)
    row([Phase.CLIMB], Trigger.LEGS_DONE, Phase.RETURNING)
    # --- home
    row([Phase.RETURNING], Trigger.HOME_REACHED, Phase.LANDING)
    row([Phase.RETURNING, Phase.LANDING], Trigger.LANDED, Phase.DONE)
    # --- the operator (bridge.mission.operator notes what it ignores before firing)
    row(ACTIVE_PHASES - {Phase.HOLD}, Trigger.PAUSE, Phase.HOLD, hold.remember)
    row([Phase.HOLD], Trigger.RESUME, "back")
    row(LEG_PHASES, Trigger.SKIP, Phase.CLIMB, cargo.skipped_by_operator)
    row([Phase.HOLD], Trigger.SKIP, "stay", cargo.skipped_by_operator, hold.skip_while_holding)
    row(ACTIVE_PHASES - LEG_PHASES - {Phase.HOLD}, Trigger.SKIP, "stay", cargo.skipped_by_operator)
    row(FLYING_PHASES, Trigger.ABORT, Phase.RETURNING)
    row(
        (GROUND_PHASES & ACTIVE_PHASES) | {Phase.HOLD},
        Trigger.ABORT_ON_GROUND,
        Phase.ABORTED,
        final.disarm,
    )
    # --- failsafes (bridge.mission.failsafes)
    low_to_align(ACTIVE_PHASES - {Phase.PREFLIGHT}, Trigger.HEARTBEAT_BACK)
    low_to_align(Phase, Trigger.TARGET_JUMP)
    for trigger in (Trigger.TARGETS_STALE, Trigger.GPS_DEGRADED, Trigger.HOOK_ERROR):
        low_to_align(LEG_PHASES, trigger)
    if cfg.missing_action == "hold":
        row(LEG_PHASES, Trigger.TARGETS_MISSING, Phase.HOLD, hold.remember)
    else:
        missing_to = Phase.RETURNING if cfg.missing_action == "return" else Phase.LANDING
        row(LEG_PHASES, Trigger.TARGETS_MISSING, missing_to)
    return t


def fire(ctx: MissionContext, trigger: Trigger, why: str = "") -> bool:
    """Apply the row for (the current phase, ``trigger``); True if the phase changed."""
    transition = ctx.table.get((ctx.phase, trigger))
    if transition is None:
        detail = f"in {ctx.phase.value}" + (f": {why}" if why else "")
        ctx.note(f"unexpected {trigger.value}", detail)
        return False
    for action in transition.actions:
        action(ctx, why)
    to = transition.to
    if to == "stay":
        return False
    go(ctx, hold.resume_target(ctx) if to == "back" else to, why)
    return True


def fire_verdict(ctx: MissionContext, verdict: Fire | None) -> bool:
    """Fire a guard's verdict, if it has one."""
    return verdict is not None and fire(ctx, *verdict)


def go(ctx: MissionContext, phase: Phase, why: str = "") -> None:
    """Enter ``phase``: the state record, the phase's timers reset, its entry action."""
    leg = ctx.leg
    where = f" bucket {leg.bucket} point {leg.point}" if leg and phase in _LEGGED else ""
    ctx.record("state", phase.value, (why + where).strip())
    if phase is Phase.ALIGN and ctx.phase in LOW_PHASES:
        ctx.report.realigns += 1
    waiting.progressed(ctx, ctx.phase, phase)
    ctx.phase = phase
    ctx.phase_since = ctx.now
    ctx.sent_at = None
    ctx.tries = 0
    ctx.align_since = None
    ctx.waiting = ""
    enter = ENTRY.get(phase)
    if enter is not None:
        enter(ctx)
