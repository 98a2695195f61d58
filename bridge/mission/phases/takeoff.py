"""TAKEOFF: ask for the climb to transit altitude until it is acknowledged; ABORTED if refused."""

from __future__ import annotations

from bridge.mission import refusals
from bridge.mission.commands import Takeoff
from bridge.mission.context import MissionContext
from bridge.mission.heights import takeoff_rel_alt_m
from bridge.mission.phases.arming import disarmed_early
from bridge.mission.triggers import Fire, Trigger


def tick(ctx: MissionContext) -> Fire | None:
    fire = disarmed_early(ctx)
    if fire is not None:
        return fire
    rel = takeoff_rel_alt_m(ctx)
    amsl = rel + (ctx.home.alt_m if ctx.home else 0.0)
    if not ctx.retry(Takeoff(rel, amsl)):
        return Trigger.REFUSED, refusals.why(ctx, "take-off refused", "takeoff")
    return None


def lift_off(ctx: MissionContext, why: str) -> None:
    """The take-off is accepted: from now on the helicopter counts as airborne."""
    ctx.airborne = True
