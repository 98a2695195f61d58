"""What moves the mission from one phase to the next: the trigger kinds the table is keyed by.

A trigger is an event as the mission reads it: an operator action, a guard's verdict (a phase's
``tick`` found the helicopter armed, at height, aligned...), an acknowledgement, a gripper
report or a failsafe. ``bridge.mission.table`` maps (phase, trigger) to a ``Transition``.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from bridge.mission.phases import Phase

if TYPE_CHECKING:
    from bridge.mission.context import MissionContext


class Trigger(enum.Enum):
    # --- the operator
    START = "start"
    PAUSE = "pause"
    RESUME = "resume"
    SKIP = "skip"
    ABORT = "abort"  # airborne: fly home
    ABORT_ON_GROUND = "abort on the ground"  # not airborne: disarm and stop
    # --- guards of the ground phases
    CHECKS_PASSED = "checks passed"
    MODE_SET = "mode set"
    REFUSED = "refused"  # a command's attempts ran out
    ARMED = "armed"
    DISARMED = "disarmed"
    RUNUP_DONE = "run-up done"
    AT_HEIGHT = "at height"
    PRESTREAMED = "set-points streamed"
    # --- acknowledgements
    INTERLOCK_RAISED = "interlock acknowledged"
    TAKEOFF_ACCEPTED = "take-off acknowledged"
    LAND_ACCEPTED = "land acknowledged"
    # --- legs
    CAPTURED = "captured"
    ALIGNED = "aligned"
    ALIGNMENT_LOST = "alignment lost"
    AT_GRAB_HEIGHT = "at grab height"
    AT_RELEASE_HEIGHT = "at release height"
    GRIPPER_OK = "gripper ok"
    REALIGN = "not settled over the point"  # at the deck, before the gripper acts
    GRAB_RETRY = "grab failed, retrying"
    GRAB_GIVE_UP = "grab failed, giving up"
    RELEASE_FAILED = "release failed"
    LATE_GRAB = "grab reported late"  # after the phase gave up: the bucket is on the hook
    LEGS_DONE = "all legs done"
    HOME_REACHED = "home reached"
    LANDED = "landed"
    # --- failsafes (bridge.mission.failsafes)
    HEARTBEAT_BACK = "heartbeat back"
    TARGET_JUMP = "target jump"
    TARGETS_STALE = "targets stale"
    TARGETS_MISSING = "targets missing"
    GPS_DEGRADED = "platform GPS degraded"
    HOOK_ERROR = "predicted hook error"  # the descent gate refuses


#: What a transition does before it enters the next phase: ``action(ctx, why)``.
Action = Callable[["MissionContext", str], None]
#: ``"stay"``: expected here, no phase change; ``"back"``: HOLD's resume, to the phase left.
Target = Phase | Literal["stay", "back"]
#: A guard's verdict: the trigger and the reason recorded with the state change.
Fire = tuple[Trigger, str]


@dataclass(frozen=True, slots=True)
class Transition:
    """The next phase and the actions run on the way (before the next phase's entry action)."""

    to: Target
    actions: tuple[Action, ...] = ()
