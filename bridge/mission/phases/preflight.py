"""PREFLIGHT: ask for streams until the helicopter is heard, then wait for every check.

The checks (``bridge.mission.state.preflight_problems``): fresh platform link, platform GPS,
the matching survey, the deck altitude, the vehicle's heartbeat, position, GPS and EKF. Each
new set of problems is noted once; when none is left the take-off point is the helicopter's
position.
"""

from __future__ import annotations

from bridge.mission import state as st
from bridge.mission.commands import RequestStreams
from bridge.mission.context import MissionContext
from bridge.mission.triggers import Fire, Trigger

STREAMS_EVERY_S = 5.0


def tick(ctx: MissionContext) -> Fire | None:
    if ctx.world.position is None and (
        ctx.streams_at is None or ctx.now - ctx.streams_at >= STREAMS_EVERY_S
    ):
        ctx.streams_at = ctx.now
        ctx.out.append(RequestStreams())
    problems = tuple(st.preflight_problems(ctx.cfg, ctx.world, ctx.guidance, ctx.now))
    if problems != ctx.preflight_seen:
        ctx.preflight_seen = problems
        if problems:
            ctx.note("preflight waiting", "; ".join(problems))
    return None if problems else (Trigger.CHECKS_PASSED, "")


def started(ctx: MissionContext, why: str) -> None:
    """Operator start (from IDLE): the mission's clock starts."""
    ctx.report.started_s = ctx.now


def passed(ctx: MissionContext, why: str) -> None:
    """Every check passed: the helicopter's position is the take-off point."""
    ctx.home = ctx.world.position
    ctx.note("preflight passed")
