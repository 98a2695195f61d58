"""What the mission waits for in each phase, and the alarm when it waits too long.

``waiting_for(ctx)`` is one line per phase guard, in the guard's own terms: the preflight
checks still failing, the acknowledgement a command waits for, the distance still to go, and
in TRANSIT, ALIGN, GRAB and RELEASE what their guards keep in ``ctx.waiting`` (the refusal
that keeps a descent from starting, ``checks.descent_refusal``: stale targets, the platform's
GPS, the hook's predicted error; the capture; the place dwell). The pilot's snapshot carries
it, so the console always says why.

``watch_stall(ctx)``: no progress (a phase change, or in TRANSIT, RETURNING and CLIMB_OUT a
metre closer) for ``MissionConfig.stall_s`` (outside IDLE, HOLD and the final phases) while no
other alarm is active raises one held ``mission stalled in PHASE``
alarm whose cause is ``waiting_for`` (``mission stalled in align: the platform to straighten
(turning +8.1 deg/s)``); the next phase change clears it. An active alarm (the
platform's GPS, targets stale, the vehicle's heartbeat) already says why the mission waits,
so it is not said twice.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from bridge.mission import checks, heights
from bridge.mission import state as st
from bridge.mission.context import MissionContext
from bridge.mission.phases import Phase

#: How much closer counts as progress in a phase that flies somewhere (TRANSIT, RETURNING,
#: CLIMB_OUT): a helicopter that cannot catch the platform is stalled, one closing in is not.
CLOSER_M = 1.0
#: Phases in which waiting is not a stall: for the operator's start or resume, or ended.
_NOT_STALLED = frozenset({Phase.IDLE, Phase.HOLD, Phase.DONE, Phase.ABORTED, Phase.FAILED})


def _preflight(ctx: MissionContext) -> str:
    return "; ".join(ctx.preflight_seen) or "the preflight checks"


def _climb_out(ctx: MissionContext) -> str:
    pos, home = ctx.world.position, ctx.home
    goal = heights.takeoff_rel_alt_m(ctx)
    if pos is None or home is None:
        return "the vehicle's position"
    return f"take-off height ({pos.alt_m - home.alt_m:.1f} of {goal:.1f} m)"


def _guarded(default: str) -> Callable[[MissionContext], str]:
    """A phase whose guard says what it waits for (``ctx.waiting``: TRANSIT, ALIGN, GRAB,
    RELEASE; a refused descent, the capture, the place dwell), ``default`` until it has."""
    return lambda ctx: ctx.waiting or default


def _returning(ctx: MissionContext) -> str:
    if ctx.autopilot_return:
        return "the autopilot's return to land and disarm"
    pos, home = ctx.world.position, ctx.home
    if pos is None or home is None:
        return "the vehicle's position"
    dist = st.horizontal_m(home.lat_deg, home.lon_deg, pos.lat_deg, pos.lon_deg)
    return f"the take-off point ({dist:.1f} m away)"


def _hook(ctx: MissionContext) -> str:
    return f"hook height {heights.hook_goal(ctx):.2f} m (commanded {ctx.hook_cmd_m:.2f} m)"


_WAITING: Mapping[Phase, Callable[[MissionContext], str]] = {
    Phase.IDLE: lambda ctx: "the operator's start",
    Phase.PREFLIGHT: _preflight,
    Phase.SET_GUIDED: lambda ctx: f"mode GUIDED (now {ctx.world.mode or 'unknown'})",
    Phase.ARMING: lambda ctx: "the vehicle to arm",
    Phase.INTERLOCK: lambda ctx: "the motor interlock's acknowledgement",
    Phase.RUNUP: lambda ctx: f"the rotor run-up ({ctx.since():.0f} of {ctx.cfg.runup_s:.0f} s)",
    Phase.TAKEOFF: lambda ctx: "the take-off's acknowledgement",
    Phase.CLIMB_OUT: _climb_out,
    Phase.OFFBOARD_PREP: lambda ctx: "set-points streaming before the mode switch",
    Phase.OFFBOARD: lambda ctx: f"the flight mode (now {ctx.world.mode or 'unknown'})",
    Phase.TRANSIT: _guarded("the leg's point"),
    Phase.ALIGN: _guarded("alignment over the point"),
    Phase.DESCEND: _hook,
    Phase.GRAB: _guarded("the gripper's report of the grab"),
    Phase.RELEASE: _guarded("the gripper's report of the release"),
    Phase.CLIMB: _hook,
    Phase.HOLD: lambda ctx: "the operator: resume, skip or abort",
    Phase.RETURNING: _returning,
    Phase.LANDING: lambda ctx: "the landing's acknowledgement and the disarm",
}


def waiting_for(ctx: MissionContext) -> str:
    """What the current phase waits for ("" once the mission has ended)."""
    if ctx.vehicle_lost:
        return "the vehicle's heartbeat"
    fn = _WAITING.get(ctx.phase)
    return "" if fn is None else fn(ctx)


def stall_alarm(phase: Phase) -> str:
    return f"mission stalled in {phase.value}"


def _distance_to_go(ctx: MissionContext) -> float | None:
    """In the phases that fly somewhere, how far is left: closing in is progress too."""
    if ctx.phase is Phase.TRANSIT:
        a = checks.alignment(ctx)
        return None if a is None else a[0]
    pos, home = ctx.world.position, ctx.home
    if pos is None or home is None:
        return None
    if ctx.phase is Phase.RETURNING and not ctx.autopilot_return:
        return st.horizontal_m(home.lat_deg, home.lon_deg, pos.lat_deg, pos.lon_deg)
    if ctx.phase is Phase.CLIMB_OUT:
        return home.alt_m + heights.takeoff_rel_alt_m(ctx) - pos.alt_m
    return None


def watch_stall(ctx: MissionContext) -> None:
    """Raise the stall alarm once no progress has come for ``stall_s``: no phase change and,
    in a phase that flies somewhere, no metre closer than before."""
    to_go = _distance_to_go(ctx)
    if to_go is not None and (ctx.closest_m is None or to_go < ctx.closest_m - CLOSER_M):
        ctx.closest_m = to_go
        ctx.progress_s = ctx.now
        ctx.clear_alarm(stall_alarm(ctx.phase), f"closing in: {to_go:.1f} m to go")
    if ctx.phase in _NOT_STALLED or ctx.alarms.active:
        return  # (a stall alarm already raised is active too)
    if ctx.now - ctx.progress_s >= ctx.cfg.stall_s:
        ctx.hold_alarm(stall_alarm(ctx.phase), waiting_for(ctx))


def progressed(ctx: MissionContext, left: Phase, entered: Phase) -> None:
    """A phase change: the stall clock starts again and a stall alarm ends."""
    ctx.progress_s = ctx.now
    ctx.closest_m = None
    ctx.clear_alarm(stall_alarm(left), f"entered {entered.value}")
