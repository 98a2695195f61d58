"""Reading the helicopter's STATUSTEXT: rotor run-up, the motor interlock, gripper outcomes.

ArduPilot's traditional helicopters announce the end of the rotor run-up; grippers and the
simulator report whether a grab or release worked. The wording differs between firmwares, so
the patterns are broad and case-insensitive.
"""

from __future__ import annotations

import re
from typing import Final

from bridge.mission.events import GripperAction, GripperOutcome

RUNUP_DONE: Final = re.compile(r"run-?\s?up\s+(is\s+)?complete", re.IGNORECASE)
#: ArduPilot saying the heli's motor interlock is engaged: its aux switch set from RC8 at boot
#: ("RC8: MotorInterlock MIDDLE", which overrides an earlier DO_AUX_FUNCTION), or a pre-arm
#: failure ("PreArm: Motor Interlock Enabled").
INTERLOCK_ENGAGED: Final = re.compile(
    r"MotorInterlock\s+(MIDDLE|HIGH)|Motor\s+Interlock\s+Enabled", re.IGNORECASE
)
_GRAB: Final = re.compile(r"\b(grab|grabbed|grip|gripped|pick(ed)?\s*up|cargo\s+on)\b", re.I)
_RELEASE: Final = re.compile(r"\b(release|released|deliver(ed)?|drop(ped)?|place[d]?)\b", re.I)
_FAIL: Final = re.compile(r"\b(fail(ed|ure)?|miss(ed)?|nothing|no\s+bucket|empty|refused)\b", re.I)
_DROPPED: Final = re.compile(r"\bdrop(ped)?\b", re.I)
_OK: Final = re.compile(
    r"\b(ok|success(ful)?|picked\s*up|grabbed|holding|delivered|placed|released)\b", re.I
)


def runup_complete(text: str) -> bool:
    """Whether a STATUSTEXT says the rotor has run up."""
    return RUNUP_DONE.search(text) is not None


def interlock_engaged(text: str) -> bool:
    """Whether a STATUSTEXT says the motor interlock is engaged."""
    return INTERLOCK_ENGAGED.search(text) is not None


def gripper_outcome_from_text(text: str) -> GripperOutcome | None:
    """A grab or release outcome named in a STATUSTEXT, or None if it names none."""
    is_grab = _GRAB.search(text) is not None
    is_release = _RELEASE.search(text) is not None
    if not (is_grab or is_release):
        return None
    head = text.split(":")[0]
    action: GripperAction = "release" if is_release and not _GRAB.search(head) else "grab"
    if action == "release" and _DROPPED.search(text) and not re.search(r"deliver", text, re.I):
        return GripperOutcome("release", False, text)
    if _FAIL.search(text):
        return GripperOutcome(action, False, text)
    if _OK.search(text):
        return GripperOutcome(action, True, text)
    return None
