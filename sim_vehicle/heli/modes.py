"""Flight-mode numbers of the two flavours and the behaviour each one flies.

ArduCopter's custom_mode numbers are pymavlink's ``mavutil.mode_mapping_acm``. PX4 packs a main
and a sub mode into custom_mode as ``main << 16 | sub << 24`` (px4_custom_mode.h). Every mode
maps to one of the simulator's behaviours (flight.py); modes a helicopter without a pilot
cannot fly (ACRO, FLIP, ...) are refused.
"""

from __future__ import annotations

from typing import Final

# the simulator's behaviours
STABILIZE, HOLD, GUIDED, TAKEOFF, LAND, RTL, FOLLOW, OFFBOARD = (
    "stabilize", "hold", "guided", "takeoff", "land", "rtl", "follow", "offboard",
)  # fmt: skip

#: ArduCopter custom_mode -> (name, behaviour)
ARDUCOPTER: Final[dict[int, tuple[str, str]]] = {
    0: ("STABILIZE", STABILIZE),
    2: ("ALT_HOLD", STABILIZE),
    4: ("GUIDED", GUIDED),
    5: ("LOITER", HOLD),
    6: ("RTL", RTL),
    9: ("LAND", LAND),
    16: ("POSHOLD", HOLD),
    17: ("BRAKE", HOLD),
    23: ("FOLLOW", FOLLOW),
}
ARDU_NUMBER: Final[dict[str, int]] = {name: n for n, (name, _) in ARDUCOPTER.items()}

# PX4 main modes and AUTO sub modes (px4_custom_mode.h)
PX4_MAIN_MANUAL, PX4_MAIN_ALTCTL, PX4_MAIN_POSCTL, PX4_MAIN_AUTO = 1, 2, 3, 4
PX4_MAIN_OFFBOARD, PX4_MAIN_STABILIZED = 6, 7
PX4_AUTO_READY, PX4_AUTO_TAKEOFF, PX4_AUTO_LOITER, PX4_AUTO_MISSION = 1, 2, 3, 4
PX4_AUTO_RTL, PX4_AUTO_LAND, PX4_AUTO_FOLLOW_TARGET = 5, 6, 8

#: PX4 (main, sub) -> (name, behaviour); sub is 0 outside AUTO
PX4: Final[dict[tuple[int, int], tuple[str, str]]] = {
    (PX4_MAIN_MANUAL, 0): ("MANUAL", STABILIZE),
    (PX4_MAIN_ALTCTL, 0): ("ALTCTL", STABILIZE),
    (PX4_MAIN_POSCTL, 0): ("POSCTL", HOLD),
    (PX4_MAIN_STABILIZED, 0): ("STABILIZED", STABILIZE),
    (PX4_MAIN_OFFBOARD, 0): ("OFFBOARD", OFFBOARD),
    (PX4_MAIN_AUTO, PX4_AUTO_TAKEOFF): ("AUTO.TAKEOFF", TAKEOFF),
    (PX4_MAIN_AUTO, PX4_AUTO_LOITER): ("AUTO.LOITER", HOLD),
    (PX4_MAIN_AUTO, PX4_AUTO_RTL): ("AUTO.RTL", RTL),
    (PX4_MAIN_AUTO, PX4_AUTO_LAND): ("AUTO.LAND", LAND),
    (PX4_MAIN_AUTO, PX4_AUTO_FOLLOW_TARGET): ("AUTO.FOLLOW_TARGET", FOLLOW),
}
PX4_BY_NAME: Final[dict[str, tuple[int, int]]] = {name: k for k, (name, _) in PX4.items()}


def px4_custom_mode(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


def px4_split(custom_mode: int) -> tuple[int, int]:
    """(main, sub) of a PX4 custom_mode; sub is kept only for AUTO."""
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF
    return main, sub if main == PX4_MAIN_AUTO else 0


class ModeTable:
    """One flavour's modes: custom_mode numbers <-> names <-> behaviours."""

    def __init__(self, flavor: str) -> None:
        self.flavor = flavor

    def lookup(self, custom_mode: int) -> tuple[str, str] | None:
        """(name, behaviour) of a custom_mode, or None when the mode is not flown here."""
        if self.flavor == "ardupilot":
            return ARDUCOPTER.get(custom_mode)
        return PX4.get(px4_split(custom_mode))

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
