"""HOLD: hover at an anchor (operator pause, or targets missing) until resumed or aborted.

The transition into HOLD remembers the phase left; RESUME goes back there, except that a
phase near the deck resumes at TRANSIT and a leg phase with no leg left at CLIMB.
"""

from __future__ import annotations

from bridge.mission.context import MissionContext
from bridge.mission.heights import freeze_anchor
from bridge.mission.phases import LEG_PHASES, Phase

#: Resuming into one of these starts the leg's approach again.
REAPPROACH = frozenset({Phase.ALIGN, Phase.DESCEND, Phase.GRAB, Phase.RELEASE})


def enter(ctx: MissionContext) -> None:
    freeze_anchor(ctx)


def remember(ctx: MissionContext, why: str) -> None:
    """On the way into HOLD: the phase to resume."""
    ctx.resume_to = ctx.phase


def resume_target(ctx: MissionContext) -> Phase:
    to = ctx.resume_to
    if to in REAPPROACH:
        to = Phase.TRANSIT
    if to in LEG_PHASES and ctx.leg is None:
        to = Phase.CLIMB
    return to


def skip_while_holding(ctx: MissionContext, why: str) -> None:
    """A bucket skipped in a hold: resume by climbing off the point it was over."""
    if ctx.resume_to in LEG_PHASES:
        ctx.resume_to = Phase.CLIMB
