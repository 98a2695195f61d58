"""RUNUP (ArduPilot heli): wait for the rotor run-up, announced in a STATUSTEXT or timed."""

from __future__ import annotations

from bridge.mission.context import MissionContext
from bridge.mission.phases import Phase
from bridge.mission.phases.arming import disarmed_early
from bridge.mission.text import runup_complete
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    fire = disarmed_early(ctx)
    if fire is not None:
        return fire
    if ctx.runup_done or ctx.since() >= ctx.cfg.runup_s:
        why = "rotor run-up complete" if ctx.runup_done else "run-up time elapsed"
        return Trigger.RUNUP_DONE, why
    return None


def on_text(ctx: MissionContext, text: str) -> None:
    """A STATUSTEXT heard in RUNUP may announce the end of the run-up."""
    if ctx.phase is Phase.RUNUP and runup_complete(text):
        ctx.runup_done = True
