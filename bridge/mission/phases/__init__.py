"""The mission's phases, the legs of the cargo run, and its report.

Each phase's guard (``tick``) and entry action (``enter``) live in a module of this package
named after it (``preflight.py``, ``align.py``, ``cargo.py`` for grab and release...); which
phase follows which is in ``bridge.mission.table``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Literal


class Phase(enum.Enum):
    IDLE = "idle"
    PREFLIGHT = "preflight"
    SET_GUIDED = "set_guided"  # ArduPilot: GUIDED before arming
    ARMING = "arming"
    INTERLOCK = "interlock"  # ArduPilot heli: raise the motor interlock
    RUNUP = "runup"  # ArduPilot heli: wait for the rotor run-up
    TAKEOFF = "takeoff"
    CLIMB_OUT = "climb_out"
    OFFBOARD_PREP = "offboard_prep"  # PX4 or follow: stream set-points before the mode switch
    OFFBOARD = "offboard"  # PX4: switch to OFFBOARD; follow: to the autopilot's follow mode
    TRANSIT = "transit"
    ALIGN = "align"
    DESCEND = "descend"
    GRAB = "grab"
    RELEASE = "release"
    CLIMB = "climb"
    HOLD = "hold"
    RETURNING = "returning"
    LANDING = "landing"
    DONE = "done"
    ABORTED = "aborted"
    FAILED = "failed"


#: Phases that fly a leg over the platform (and need its targets).
LEG_PHASES = frozenset(
    {Phase.TRANSIT, Phase.ALIGN, Phase.DESCEND, Phase.GRAB, Phase.RELEASE, Phase.CLIMB}
)
#: Phases near the deck, left at once when targets go stale or the GPS degrades.
LOW_PHASES = frozenset({Phase.DESCEND, Phase.GRAB, Phase.RELEASE})
#: Phases before take-off, in which an abort disarms instead of flying home.
GROUND_PHASES = frozenset(
    {
        Phase.IDLE,
        Phase.PREFLIGHT,
        Phase.SET_GUIDED,
        Phase.ARMING,
        Phase.INTERLOCK,
        Phase.RUNUP,
        Phase.TAKEOFF,
    }
)
FINAL_PHASES = frozenset({Phase.DONE, Phase.ABORTED, Phase.FAILED})


@dataclass(frozen=True, slots=True)
class Leg:
    """One leg: fly bucket ``bucket`` to bucket point ``point`` and grab or release there."""

    bucket: int
    point: int
    action: Literal["grab", "release"]


def legs_for(buckets: tuple[int, ...]) -> tuple[Leg, ...]:
    """Grab at point i, release at point i+4, for each bucket in order."""
    out: list[Leg] = []
    for b in buckets:
        if not 1 <= b <= 4:
            raise ValueError(f"bucket {b} is not in 1..4")
        out += [Leg(b, b, "grab"), Leg(b, b + 4, "release")]
    return tuple(out)


@dataclass(slots=True)
class MissionReport:
    """How far the mission got."""

    delivered: list[int] = field(default_factory=list)
    skipped: list[int] = field(default_factory=list)
    dropped: list[int] = field(default_factory=list)
    grab_attempts: int = 0
    #: Releases commanded (the gripper opened over a place point).
    place_attempts: int = 0
    #: Times the hook climbed back from near the deck to align again (drifted, the descent
    #: gate refused, not settled within the place tolerance, a failed grab).
    realigns: int = 0
    alarms: int = 0
    started_s: float | None = None
    finished_s: float | None = None
