"""DONE, ABORTED, FAILED: the phases the mission ends in.

DONE's entry lowers the interlock (ArduPilot); an abort or a failure on the ground lowers
the interlock and disarms on the way (``disarm``, ``fail``).
"""

from __future__ import annotations

from bridge.mission.commands import Disarm, MotorInterlock
from bridge.mission.context import MissionContext
from bridge.mission.phases import Phase


def enter_done(ctx: MissionContext) -> None:
    ctx.report.finished_s = ctx.now
    if ctx.ardupilot:
        ctx.out.append(MotorInterlock(False))


def disarm(ctx: MissionContext, why: str) -> None:
    """On the ground: lower the interlock, disarm, and end the mission."""
    if ctx.world.armed or ctx.phase in (Phase.INTERLOCK, Phase.RUNUP, Phase.TAKEOFF):
        if ctx.ardupilot:
            ctx.out.append(MotorInterlock(False))
        ctx.out.append(Disarm())
    ctx.report.finished_s = ctx.now


def fail(ctx: MissionContext, why: str) -> None:
    ctx.alarm("mission failed", why)
    disarm(ctx, why)
