"""Flight-mode numbers of the two flavours and the behaviour each one flies.

The numbers and names are bridge.modes' (ArduCopter's ``mode_mapping_acm``; PX4's main and
sub mode packed as ``main << 16 | sub << 24``, named as PX4 names them, AUTO.LOITER); what is
the simulator's own is the behaviour (flight.py) each mode flies. Modes a helicopter without a
pilot cannot fly (ACRO, FLIP, ...) are refused.
"""

from __future__ import annotations

from typing import Final

from bridge.modes import (
    ARDUCOPTER_MODES,
    PX4_AUTO_FOLLOW_TARGET,
    PX4_AUTO_LAND,
    PX4_AUTO_LOITER,
    PX4_AUTO_RTL,
    PX4_AUTO_TAKEOFF,
    PX4_MAIN_ALTCTL,
    PX4_MAIN_AUTO,
    PX4_MAIN_MANUAL,
    PX4_MAIN_OFFBOARD,
    PX4_MAIN_POSCTL,
    PX4_MAIN_STABILIZED,
    PX4_NAMES,
    px4_custom_mode,
    px4_split,
)

__all__ = ["PX4_BY_NAME", "PX4_MAIN_OFFBOARD", "ModeTable", "px4_custom_mode"]

# the simulator's behaviours
STABILIZE, HOLD, GUIDED, TAKEOFF, LAND, RTL, FOLLOW, OFFBOARD = (
    "stabilize", "hold", "guided", "takeoff", "land", "rtl", "follow", "offboard",
)  # fmt: skip

#: ArduCopter custom_mode -> (name, behaviour); the names are bridge.modes'
ARDUCOPTER: Final[dict[int, tuple[str, str]]] = {
    n: (ARDUCOPTER_MODES[n], behaviour)
    for n, behaviour in {
        0: STABILIZE, 2: STABILIZE, 4: GUIDED, 5: HOLD, 6: RTL, 9: LAND, 16: HOLD, 17: HOLD,
        23: FOLLOW,
    }.items()
}  # fmt: skip
ARDU_NUMBER: Final[dict[str, int]] = {name: n for n, (name, _) in ARDUCOPTER.items()}

#: PX4 (main, sub) -> (name, behaviour); sub is 0 outside AUTO; PX4's own names (AUTO.LOITER)
PX4: Final[dict[tuple[int, int], tuple[str, str]]] = {
    key: (PX4_NAMES[key], behaviour)
    for key, behaviour in {
        (PX4_MAIN_MANUAL, 0): STABILIZE,
        (PX4_MAIN_ALTCTL, 0): STABILIZE,
        (PX4_MAIN_POSCTL, 0): HOLD,
        (PX4_MAIN_STABILIZED, 0): STABILIZE,
        (PX4_MAIN_OFFBOARD, 0): OFFBOARD,
        (PX4_MAIN_AUTO, PX4_AUTO_TAKEOFF): TAKEOFF,
        (PX4_MAIN_AUTO, PX4_AUTO_LOITER): HOLD,
        (PX4_MAIN_AUTO, PX4_AUTO_RTL): RTL,
        (PX4_MAIN_AUTO, PX4_AUTO_LAND): LAND,
        (PX4_MAIN_AUTO, PX4_AUTO_FOLLOW_TARGET): FOLLOW,
    }.items()
}
PX4_BY_NAME: Final[dict[str, tuple[int, int]]] = {name: k for k, (name, _) in PX4.items()}


class ModeTable:
    """One flavour's modes: custom_mode numbers <-> names <-> behaviours."""

    def __init__(self, flavor: str) -> None:
        self.flavor = flavor

    def lookup(self, custom_mode: int) -> tuple[str, str] | None:
        """(name, behaviour) of a custom_mode, or None when the mode is not flown here."""
        if self.flavor == "ardupilot":
            return ARDUCOPTER.get(custom_mode)
        main, sub = px4_split(custom_mode)
        return PX4.get((main, sub if main == PX4_MAIN_AUTO else 0))

    def number(self, name: str) -> int:
        """custom_mode of a mode name (KeyError for a name this flavour does not have)."""
        if self.flavor == "ardupilot":
            return ARDU_NUMBER[name]
        return px4_custom_mode(*PX4_BY_NAME[name])

    def name_for(self, behaviour: str) -> str:
        """The mode this flavour enters for a behaviour it starts itself (failsafes, take-off)."""
        if self.flavor == "ardupilot":
            return {HOLD: "LOITER", RTL: "RTL", LAND: "LAND", TAKEOFF: "GUIDED"}.get(
                behaviour, "STABILIZE"
            )
        return {
            HOLD: "AUTO.LOITER",
            RTL: "AUTO.RTL",
            LAND: "AUTO.LAND",
            TAKEOFF: "AUTO.TAKEOFF",
            STABILIZE: "POSCTL",
        }.get(behaviour, "AUTO.LOITER")
