"""The operator's actions: start, pause, resume, skip, abort.

Every action is recorded (``Record`` kind ``operator``). One that makes no sense in the
current phase is noted with the reason (``pause ignored: already holding``...); the others
fire their trigger, and the table says where it leads.
"""

from __future__ import annotations

from bridge.mission.context import MissionContext
from bridge.mission.events import OperatorAction
from bridge.mission.phases import FINAL_PHASES, GROUND_PHASES, Phase
from bridge.mission.table import fire
from bridge.mission.triggers import Trigger


def on_operator(ctx: MissionContext, event: OperatorAction) -> None:
    phase, kind = ctx.phase, event.kind
    ctx.record("operator", kind, f"in {phase.value}")
    if kind == "start":
        if phase is Phase.IDLE:
            fire(ctx, Trigger.START, "operator start")
        else:
            ctx.note("start ignored", f"mission already {phase.value}")
    elif phase in FINAL_PHASES or phase is Phase.IDLE:
        ctx.note(f"{kind} ignored", f"mission {phase.value}")
    elif kind == "pause":
        if phase is Phase.HOLD:
            ctx.note("pause ignored", "already holding")
        else:
            fire(ctx, Trigger.PAUSE, "operator pause")
    elif kind == "resume":
        if phase is not Phase.HOLD:
            ctx.note("resume ignored", f"not holding ({phase.value})")
        else:
            fire(ctx, Trigger.RESUME, "resumed")
    elif kind == "skip":
        _skip(ctx)
    elif kind == "abort":
        _abort(ctx)


def _skip(ctx: MissionContext) -> None:
    leg = ctx.leg
    if leg is None:
        ctx.note("skip ignored", "no bucket left")
    elif leg.action == "release":
        ctx.note("skip refused", f"carrying bucket {leg.bucket}: place it or abort")
    else:
        fire(ctx, Trigger.SKIP, "bucket skipped")


def _abort(ctx: MissionContext) -> None:
    phase = ctx.phase
    if phase in (Phase.LANDING, Phase.RETURNING):
        ctx.note("abort ignored", f"already {phase.value}")
    elif phase in GROUND_PHASES or (phase is Phase.HOLD and not ctx.airborne):
        fire(ctx, Trigger.ABORT_ON_GROUND, "operator abort")
    else:
        fire(ctx, Trigger.ABORT, "operator abort")
