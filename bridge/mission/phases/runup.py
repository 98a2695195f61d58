"""RUNUP (ArduPilot heli): wait for the rotor run-up, announced in a STATUSTEXT or timed.

The time is the vehicle's H_RSC_RUNUP_TIME (asked for in PREFLIGHT) plus ``runup_margin_s``;
ArduPilot announces no end of the run-up (measured on the heli SITL), so the wait is what
counts. Not read from the vehicle: the configured ``runup_s``, with an alarm that says so.
"""

from __future__ import annotations

import math
from typing import Final

from bridge.mission.context import MissionContext
from bridge.mission.phases import Phase
from bridge.mission.phases.arming import disarmed_early
from bridge.mission.text import runup_complete
from bridge.mission.triggers import Fire, Trigger

RUNUP_PARAM: Final = "H_RSC_RUNUP_TIME"
#: A run-up time outside this range is not taken from the vehicle.
RUNUP_MAX_S: Final = 120.0


def tick(ctx: MissionContext) -> Fire | None:
    fire = disarmed_early(ctx)
    if fire is not None:
        return fire
    if ctx.runup_done or ctx.since() >= runup_wait_s(ctx):
        why = "rotor run-up complete" if ctx.runup_done else "run-up time elapsed"
        return Trigger.RUNUP_DONE, why
    return None


def vehicle_runup_s(ctx: MissionContext) -> float | None:
    """H_RSC_RUNUP_TIME as the vehicle reported it, if it is a sane time."""
    value = ctx.world.params.get(RUNUP_PARAM)
    if value is None or not math.isfinite(value) or not 0.0 <= value <= RUNUP_MAX_S:
        return None
    return value


def runup_wait_s(ctx: MissionContext) -> float:
    read = vehicle_runup_s(ctx)
    return ctx.cfg.runup_s if read is None else read + ctx.cfg.runup_margin_s


def enter(ctx: MissionContext) -> None:
    """Entering RUNUP: say how long the wait is, and alarm when it is a guess."""
    read = vehicle_runup_s(ctx)
    if read is None:
        ctx.alarm("run-up time not read", f"{RUNUP_PARAM} unknown: waiting {ctx.cfg.runup_s:g} s")
    else:
        ctx.note("run-up", f"{RUNUP_PARAM} {read:g} s + {ctx.cfg.runup_margin_s:g} s margin")


def on_text(ctx: MissionContext, text: str) -> None:
    """A STATUSTEXT heard in RUNUP may announce the end of the run-up."""
    if ctx.phase is Phase.RUNUP and runup_complete(text):
        ctx.runup_done = True
