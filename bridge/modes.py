"""Flight-mode numbers and names for ArduPilot copters (heli included) and PX4, both ways.

ArduPilot puts its mode number in HEARTBEAT.custom_mode (ArduCopter's ``Mode::Number``; a
traditional helicopter, MAV_TYPE_HELICOPTER, runs ArduCopter and uses the same table). PX4
packs ``custom_mode`` as ``px4_custom_mode``: main mode in bits 16-23, sub mode in bits 24-31.
The tables are the ones pymavlink's mavutil uses (``mode_mapping_acm``, ``interpret_px4_mode``)
plus the newer PX4 entries from its ``px4_custom_mode.h``. ``mode_name`` gives mavutil's
names (the vehicle state and the console: MAVProxy and pymavlink users see the same words);
``flavor_mode_name`` each autopilot's own (PX4's ``AUTO.LOITER``; the mission's, the MAVSDK
converter's and the simulator's). ``MISSION_MODES`` is the one place the mission's flight modes
(guided, follow, hold, return, land) become each flavour's modes; ``mode_number`` turns any
name back into the ``custom_mode`` word. This is the only mode table: the mission, its command
encoder and the simulated helicopter all read it.
"""

from __future__ import annotations

from typing import Final

#: ArduCopter (and heli) mode numbers -> names; pymavlink's ``mode_mapping_acm``.
ARDUCOPTER_MODES: Final[dict[int, str]] = {
    0: "STABILIZE",
    1: "ACRO",
    2: "ALT_HOLD",
    3: "AUTO",
    4: "GUIDED",
    5: "LOITER",
    6: "RTL",
    7: "CIRCLE",
    8: "POSITION",
    9: "LAND",
    10: "OF_LOITER",
    11: "DRIFT",
    13: "SPORT",
    14: "FLIP",
    15: "AUTOTUNE",
    16: "POSHOLD",
    17: "BRAKE",
    18: "THROW",
    19: "AVOID_ADSB",
    20: "GUIDED_NOGPS",
    21: "SMART_RTL",
    22: "FLOWHOLD",
    23: "FOLLOW",
    24: "ZIGZAG",
    25: "SYSTEMID",
    26: "AUTOROTATE",
    27: "AUTO_RTL",
    28: "TURTLE",
    29: "RATE_ACRO",
}
ARDUCOPTER_NUMBERS: Final[dict[str, int]] = {v: k for k, v in ARDUCOPTER_MODES.items()}

# PX4 main modes (px4_custom_mode.h, PX4_CUSTOM_MAIN_MODE_*).
PX4_MAIN_MANUAL: Final = 1
PX4_MAIN_ALTCTL: Final = 2
PX4_MAIN_POSCTL: Final = 3
PX4_MAIN_AUTO: Final = 4
PX4_MAIN_ACRO: Final = 5
PX4_MAIN_OFFBOARD: Final = 6
PX4_MAIN_STABILIZED: Final = 7
PX4_MAIN_RATTITUDE: Final = 8

# PX4 AUTO sub modes (PX4_CUSTOM_SUB_MODE_AUTO_*).
PX4_AUTO_READY: Final = 1
PX4_AUTO_TAKEOFF: Final = 2
PX4_AUTO_LOITER: Final = 3
PX4_AUTO_MISSION: Final = 4
PX4_AUTO_RTL: Final = 5
PX4_AUTO_LAND: Final = 6
PX4_AUTO_RTGS: Final = 7
PX4_AUTO_FOLLOW_TARGET: Final = 8
PX4_AUTO_PRECLAND: Final = 9

#: PX4's modes, one row each: (main, sub), mavutil's name (``px4_map``: what the vehicle state
#: and the console show), PX4's own name (px4_custom_mode.h, ``AUTO.`` before a sub mode: what
#: the mission, MAVSDK's converter and the simulator use). Sub 0 for modes without sub modes.
PX4_TABLE: Final[tuple[tuple[tuple[int, int], str, str], ...]] = (
    ((PX4_MAIN_MANUAL, 0), "MANUAL", "MANUAL"),
    ((PX4_MAIN_ALTCTL, 0), "ALTCTL", "ALTCTL"),
    ((PX4_MAIN_POSCTL, 0), "POSCTL", "POSCTL"),
    ((PX4_MAIN_ACRO, 0), "ACRO", "ACRO"),
    ((PX4_MAIN_OFFBOARD, 0), "OFFBOARD", "OFFBOARD"),
    ((PX4_MAIN_STABILIZED, 0), "STABILIZED", "STABILIZED"),
    ((PX4_MAIN_RATTITUDE, 0), "RATTITUDE", "RATTITUDE"),
    ((PX4_MAIN_AUTO, PX4_AUTO_READY), "READY", "AUTO.READY"),
    ((PX4_MAIN_AUTO, PX4_AUTO_TAKEOFF), "TAKEOFF", "AUTO.TAKEOFF"),
    ((PX4_MAIN_AUTO, PX4_AUTO_LOITER), "LOITER", "AUTO.LOITER"),
    ((PX4_MAIN_AUTO, PX4_AUTO_MISSION), "MISSION", "AUTO.MISSION"),
    ((PX4_MAIN_AUTO, PX4_AUTO_RTL), "RTL", "AUTO.RTL"),
    ((PX4_MAIN_AUTO, PX4_AUTO_LAND), "LAND", "AUTO.LAND"),
    ((PX4_MAIN_AUTO, PX4_AUTO_RTGS), "RTGS", "AUTO.RTGS"),
    ((PX4_MAIN_AUTO, PX4_AUTO_FOLLOW_TARGET), "FOLLOWME", "AUTO.FOLLOW_TARGET"),
    ((PX4_MAIN_AUTO, PX4_AUTO_PRECLAND), "PRECLAND", "AUTO.PRECLAND"),
)
#: PX4 (main, sub) -> mavutil's name.
PX4_MODES: Final[dict[tuple[int, int], str]] = {key: name for key, name, _ in PX4_TABLE}
#: PX4 (main, sub) -> PX4's own name (``AUTO.LOITER``).
PX4_NAMES: Final[dict[tuple[int, int], str]] = {key: name for key, _, name in PX4_TABLE}
#: PX4 mode names, in either spelling (``LOITER`` or ``AUTO.LOITER``) -> (main, sub).
PX4_NUMBERS: Final[dict[str, tuple[int, int]]] = {
    name: key for key, *names in PX4_TABLE for name in names
}

MAV_AUTOPILOT_ARDUPILOTMEGA: Final = 3
MAV_AUTOPILOT_PX4: Final = 12
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED: Final = 1


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's ``custom_mode`` word from its main and sub mode."""
    return ((main & 0xFF) << 16) | ((sub & 0xFF) << 24)


def px4_split(custom_mode: int) -> tuple[int, int]:
    """(main, sub) from PX4's ``custom_mode`` word."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def px4_mode_name(custom_mode: int) -> str:
    """The PX4 mode name, or ``Mode(main.sub)`` for one this table does not know."""
    main, sub = px4_split(custom_mode)
    name = PX4_MODES.get((main, sub if main == PX4_MAIN_AUTO else 0))
    return name if name is not None else f"Mode({main}.{sub})"


def ardupilot_mode_name(custom_mode: int) -> str:
    """The ArduCopter mode name, or ``Mode(N)`` for an unknown number."""
    return ARDUCOPTER_MODES.get(custom_mode, f"Mode({custom_mode})")


def mode_name(autopilot: int, base_mode: int, custom_mode: int) -> str:
    """A HEARTBEAT's mode as mavutil's ``mode_string_v10`` names it (copter family)."""
    if autopilot == MAV_AUTOPILOT_PX4:
        return px4_mode_name(custom_mode)
    if not base_mode & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return f"Mode(0x{base_mode:08x})"
    return ardupilot_mode_name(custom_mode)


def mode_number(autopilot: int, name: str) -> int:
    """The ``custom_mode`` word for a mode name; ``KeyError`` names an unknown mode."""
    key = name.upper()
    if autopilot == MAV_AUTOPILOT_PX4:
        if key not in PX4_NUMBERS:
            raise KeyError(f"unknown PX4 mode {name!r}")
        return px4_custom_mode(*PX4_NUMBERS[key])
    if key not in ARDUCOPTER_NUMBERS:
        raise KeyError(f"unknown ArduCopter mode {name!r}")
    return ARDUCOPTER_NUMBERS[key]


# --- the mission's flavours ----------------------------------------------------------------

#: The autopilot each flavour flies (its HEARTBEAT.autopilot).
AUTOPILOTS: Final[dict[str, int]] = {
    "ardupilot": MAV_AUTOPILOT_ARDUPILOTMEGA,
    "px4": MAV_AUTOPILOT_PX4,
}
#: The mission's flight modes (``bridge.mission.commands.FlightMode``) by each flavour's name
#: for them. ArduCopter GUIDED 4, FOLLOW 23, BRAKE 17 (hold: BRAKE needs no pilot input,
#: unlike LOITER), RTL 6, LAND 9; PX4 OFFBOARD (6, 0), AUTO.FOLLOW_TARGET (4, 8),
#: AUTO.LOITER (4, 3), AUTO.RTL (4, 5), AUTO.LAND (4, 6).
MISSION_MODES: Final[dict[str, dict[str, str]]] = {
    "ardupilot": {
        "guided": "GUIDED", "follow": "FOLLOW", "hold": "BRAKE", "return": "RTL", "land": "LAND",
    },
    "px4": {
        "guided": "OFFBOARD", "follow": "AUTO.FOLLOW_TARGET", "hold": "AUTO.LOITER",
        "return": "AUTO.RTL", "land": "AUTO.LAND",
    },
}  # fmt: skip
#: The same as ``custom_mode`` words (what DO_SET_MODE asks for).
MISSION_MODE_NUMBERS: Final[dict[str, dict[str, int]]] = {
    flavor: {mode: mode_number(AUTOPILOTS[flavor], name) for mode, name in names.items()}
    for flavor, names in MISSION_MODES.items()
}


def flavor_mode_name(flavor: str, custom_mode: int) -> str:
    """A HEARTBEAT ``custom_mode`` by the flavour's own name: ArduCopter's (GUIDED, LAND),
    PX4's (OFFBOARD, AUTO.LAND); ``Mode(...)`` for one the tables do not know."""
    if flavor == "ardupilot":
        return ardupilot_mode_name(custom_mode)
    main, sub = px4_split(custom_mode)
    name = PX4_NAMES.get((main, sub if main == PX4_MAIN_AUTO else 0))
    return name if name is not None else f"Mode({main}.{sub})"
