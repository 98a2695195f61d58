"""Refusals, read with the autopilot's own reason, and the pre-arm checks that pace arming.

A COMMAND_ACK that is not accepted carries only a MAV_RESULT. The autopilot says why in a
STATUSTEXT around it: ArduPilot queues "Arm: Accels inconsistent" while it handles the command
and its ACK leaves first (measured on the heli SITL), deckhand's simulator sends the text
first. So a refusal takes the first text at warning severity or worse heard from its moment
on, waiting up to ``REASON_AFTER_S`` for it, or else the last one heard up to
``REASON_BEFORE_S`` before; then it is recorded once, as an alarm ``<command> refused`` with
the reason and the result ("Arm: Accels inconsistent (MAV_RESULT 4)").

ArduPilot names a failed pre-arm check "PreArm: ..." when it checks on its own (once a second
while disarmed) and "Arm: ..." when it checks at an arming command (AP_Arming::check_failed).
A refused arm with such a reason is retried when the vehicle's SYS_STATUS reports its pre-arm
checks passing again (MAV_SYS_STATUS_PREARM_CHECK healthy, heard after the refusal), not
after a fixed period: ``PrearmWait``, which ``bridge.mission.phases.arming`` keeps.
"""

from __future__ import annotations

from typing import Final

from bridge.mission.context import MissionContext, PrearmWait, Refusal
from bridge.mission.phases import Phase

REASON_BEFORE_S: Final = 1.0
REASON_AFTER_S: Final = 0.5
#: MAV_SEVERITY_WARNING: a text at least this severe may be a refusal's reason.
WARNING: Final = 4
#: Refusals noted, not alarmed: a message rate the vehicle will not set changes no flight.
QUIET: Final = frozenset({"streams"})


def refused(ctx: MissionContext, command: str, result: str) -> None:
    """A refused COMMAND_ACK: recorded once its reason is known (``settle``)."""
    ctx.refusals.append(Refusal(command, result, ctx.now))
    settle(ctx)


def heard_text(ctx: MissionContext, severity: int, text: str) -> None:
    """A STATUSTEXT: kept a while (it may be a refusal's reason)."""
    ctx.world.texts.append((ctx.now, severity, text))
    if text.startswith("PreArm"):
        ctx.world.prearm_text = text
    settle(ctx)


def settle(ctx: MissionContext) -> None:
    """Record the refusals whose reason has arrived, or whose wait for it is over."""
    waiting: list[Refusal] = []
    for r in ctx.refusals:
        reason, certain = _reason(ctx, r)
        if certain or ctx.now - r.at_s >= REASON_AFTER_S:
            r.reason = reason
            _record(ctx, r)
        else:
            waiting.append(r)
    ctx.refusals = waiting


def _reason(ctx: MissionContext, r: Refusal) -> tuple[str, bool]:
    """(the reason, whether it is final): a text from the refusal's moment on is final."""
    before = ""
    for t, severity, text in ctx.world.texts:
        if severity > WARNING or t < r.at_s - REASON_BEFORE_S:
            continue
        if t >= r.at_s:
            return text, True
        before = text
    return before, False


def _record(ctx: MissionContext, r: Refusal) -> None:
    ctx.last_refusal = r
    if r.command in QUIET:
        ctx.note(f"{r.command} refused", r.line())
        return
    ctx.alarm(f"{r.command} refused", r.line())
    prearm_known = ctx.world.prearm_ok is not None
    if r.command == "arm" and ctx.phase is Phase.ARMING and r.prearm and prearm_known:
        ctx.prearm_wait = PrearmWait(r.at_s)
        ctx.note("arming waits", "for the vehicle's pre-arm checks to pass")


def why(ctx: MissionContext, what: str, command: str) -> str:
    """``what``, with the reason of the last refusal of ``command`` when that was the last."""
    r = ctx.last_refusal
    return f"{what}: {r.line()}" if r is not None and r.command == command else what


def prearm_ready(ctx: MissionContext) -> bool:
    """After a pre-arm refusal: whether the checks were reported passing since (True when not
    waiting). An attempt the autopilot's checks paced (they failed in between) is given back."""
    wait = ctx.prearm_wait
    w = ctx.world
    if wait is None:
        return True
    if not (w.prearm_ok and w.prearm_s > wait.since_s):
        return False
    ctx.prearm_wait = None
    if wait.saw_failing:
        ctx.tries = max(ctx.tries - 1, 0)
        ctx.sent_at = None  # at once: the autopilot says it is ready
    return True


def prearm_heard(ctx: MissionContext, ok: bool) -> None:
    """SYS_STATUS's pre-arm bit."""
    w = ctx.world
    w.prearm_ok, w.prearm_s = ok, ctx.now
    if ok:
        w.prearm_text = ""
    elif ctx.prearm_wait is not None:
        ctx.prearm_wait.saw_failing = True
