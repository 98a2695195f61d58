"""PREFLIGHT: ask for streams until the helicopter is heard, then wait for every check.

``ask_streams`` also runs in IDLE (``Mission.tick``): the streams are asked for as soon as the
helicopter's heartbeat is heard, so its telemetry is shown and recorded before any start.

The checks (``bridge.mission.state.preflight_problems``): fresh platform link, platform GPS,
the matching survey, the deck altitude, the vehicle's heartbeat, position, GPS and EKF, and
the autopilot's own pre-arm checks where it reports them (SYS_STATUS). Each new set of
problems is noted once; when none is left the take-off point is the helicopter's position.

ArduPilot heli: a fresh one boots with the motor interlock engaged, and its pre-arm checks do
not run until it is lowered (then "Accels inconsistent" for 10 s): the interlock is lowered
here (MAV_CMD_DO_AUX_FUNCTION 32, low) as soon as the vehicle is heard disarmed, so those
seconds pass while its EKF waits for GPS, and again when the vehicle says it is engaged (at
boot its RC8 sets the switch a second or so after it answers: ``on_text``); and
H_RSC_RUNUP_TIME is asked for, for RUNUP. PX4: its offboard-loss failsafe is set and read back
(``bridge.mission.px4_params``) before the mission may arm.
"""

from __future__ import annotations

from bridge.mission import px4_params, refusals
from bridge.mission import state as st
from bridge.mission.commands import MotorInterlock, ReadParam, RequestStreams
from bridge.mission.context import MissionContext
from bridge.mission.phases.runup import RUNUP_PARAM
from bridge.mission.text import interlock_engaged
from bridge.mission.triggers import Fire, Trigger

STREAMS_EVERY_S = 5.0


def ask_streams(ctx: MissionContext, heard_only: bool = False) -> None:
    """Ask for the streams every ``STREAMS_EVERY_S`` while no fresh position is heard (none
    yet, or the vehicle rebooted and forgot); ``heard_only``: only once a heartbeat came."""
    w = ctx.world
    if heard_only and w.heartbeat_s is None:
        return
    fresh = w.position is not None and ctx.now - w.position_s < STREAMS_EVERY_S
    if not fresh and (ctx.streams_at is None or ctx.now - ctx.streams_at >= STREAMS_EVERY_S):
        ctx.streams_at = ctx.now
        ctx.out.append(RequestStreams())


def tick(ctx: MissionContext) -> Fire | None:
    ask_streams(ctx)
    if ctx.ardupilot and st.heartbeat_ok(ctx.cfg, ctx.world, ctx.now):
        _ask_runup_time(ctx)
        if not (ctx.world.interlock_low or ctx.world.armed or ctx.retry(MotorInterlock(False))):
            return Trigger.REFUSED, refusals.why(ctx, "motor interlock not lowered", "interlock")
    if not ctx.ardupilot and st.heartbeat_ok(ctx.cfg, ctx.world, ctx.now):
        px4_params.write(ctx)
    found = st.preflight_problems(ctx.cfg, ctx.world, ctx.guidance, ctx.now)
    problems = tuple(found + px4_params.problems(ctx))
    if problems != ctx.preflight_seen:
        ctx.preflight_seen = problems
        if problems:
            ctx.note("preflight waiting", "; ".join(problems))
    return None if problems else (Trigger.CHECKS_PASSED, "")


def _ask_runup_time(ctx: MissionContext) -> None:
    if RUNUP_PARAM in ctx.world.params:
        return
    if ctx.params_at is None or ctx.now - ctx.params_at >= STREAMS_EVERY_S:
        ctx.params_at = ctx.now
        ctx.out.append(ReadParam(RUNUP_PARAM))


def on_text(ctx: MissionContext, text: str) -> None:
    """ArduPilot says the interlock is engaged (its RC8 setting the switch at boot, after our
    lowering was acknowledged): not low any more, so it is lowered again."""
    w = ctx.world
    if w.interlock_low and not w.armed and interlock_engaged(text):
        w.interlock_low = False
        ctx.note("motor interlock engaged", text)


def started(ctx: MissionContext, why: str) -> None:
    """Operator start (from IDLE): the mission's clock starts."""
    ctx.report.started_s = ctx.now


def passed(ctx: MissionContext, why: str) -> None:
    """Every check passed: the helicopter's position is the take-off point."""
    ctx.home = ctx.world.position
    ctx.note("preflight passed")
