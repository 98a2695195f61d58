"""OFFBOARD_PREP (PX4, or follow): stream set-points at an anchor before the mode switch."""

from __future__ import annotations

from bridge.mission.context import MissionContext
from bridge.mission.heights import freeze_anchor
from bridge.mission.triggers import Fire, Trigger


def enter(ctx: MissionContext) -> None:
    freeze_anchor(ctx)


def tick(ctx: MissionContext) -> Fire | None:
    if ctx.since() >= ctx.cfg.offboard_prestream_s:
        return Trigger.PRESTREAMED, "set-points streaming"
    return None
