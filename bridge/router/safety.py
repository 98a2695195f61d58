"""What an endpoint's message would do to the helicopter, for the router's safety rule.

While the mission flies, a message from an endpoint that would move the helicopter, disarm it
or change its mode (``moves_vehicle``: mode changes, arming and disarming, set-points and
manual control, mission items, and the commands that fly, stop the rotor, drop the cargo or
reboot) is refused unless the endpoint is marked ``control=1``. ``requested_mode`` is the mode
a message asks for, by the flavour's own name (``bridge.modes``): the router compares it with
the mission's mode to tell when the safety pilot's ground station takes the helicopter over.
MAVProxy has the same idea in its ``mavfwd`` / ``mavfwd_disarmed`` settings (forwarded control
refused, or allowed only while disarmed); here the line is the mission, not the arming.
"""

from __future__ import annotations

from typing import Any, Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.modes import MISSION_MODES, flavor_mode_name, px4_custom_mode

M = mavlink

#: Messages that command the helicopter's motion, mode or mission by themselves.
MOVING_MESSAGES: Final = frozenset({
    "SET_MODE", "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT",
    "SET_ATTITUDE_TARGET", "SET_ACTUATOR_CONTROL_TARGET", "MANUAL_CONTROL",
    "RC_CHANNELS_OVERRIDE", "FOLLOW_TARGET", "MISSION_ITEM", "MISSION_ITEM_INT",
    "MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "MISSION_WRITE_PARTIAL_LIST",
    "SET_HOME_POSITION",
})  # fmt: skip

#: COMMAND_LONG / COMMAND_INT commands that move, disarm, change the mode or the mission.
MOVING_COMMANDS: Final = frozenset({
    M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_CMD_NAV_TAKEOFF,
    M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_LOITER_UNLIM,
    M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_GUIDED_ENABLE,
    M.MAV_CMD_NAV_FOLLOW, M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_DO_CHANGE_SPEED,
    M.MAV_CMD_DO_ORBIT, M.MAV_CMD_DO_FOLLOW, M.MAV_CMD_DO_GUIDED_LIMITS,
    M.MAV_CMD_DO_FLIGHTTERMINATION, M.MAV_CMD_DO_MOTOR_TEST, M.MAV_CMD_MISSION_START,
    M.MAV_CMD_DO_PAUSE_CONTINUE, M.MAV_CMD_DO_JUMP, M.MAV_CMD_DO_LAND_START,
    M.MAV_CMD_DO_SET_MISSION_CURRENT, M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_DO_SET_SERVO,
    M.MAV_CMD_DO_AUX_FUNCTION, M.MAV_CMD_DO_GRIPPER, M.MAV_CMD_DO_WINCH,
    M.MAV_CMD_DO_SET_ROI_LOCATION, M.MAV_CMD_CONDITION_YAW, M.MAV_CMD_DO_FENCE_ENABLE,
    M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN,
})  # fmt: skip

_COMMANDS: Final = ("COMMAND_LONG", "COMMAND_INT")
#: Commands that put an autopilot in a mode of the mission's table without DO_SET_MODE.
_MODE_COMMANDS: Final = {
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: "return",
    M.MAV_CMD_NAV_LAND: "land",
}
_LOITER: Final = {"ardupilot": "LOITER", "px4": "AUTO.LOITER"}


def moves_vehicle(msg: Any) -> str | None:
    """What ``msg`` would do to the helicopter (``SET_MODE``, ``COMMAND_LONG DO_SET_MODE``...),
    or None for a message that only asks or tells (parameters, streams, heartbeats)."""
    kind = msg.get_type()
    if kind in MOVING_MESSAGES:
        return str(kind)
    if kind in _COMMANDS and int(msg.command) in MOVING_COMMANDS:
        return f"{kind} {_command_name(int(msg.command))}"
    return None


def _command_name(command: int) -> str:
    entry = M.enums["MAV_CMD"].get(command)
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else str(command)


def requested_mode(msg: Any, flavor: str) -> str | None:
    """The mode ``msg`` asks the autopilot for, by the flavour's name (``RTL``, ``AUTO.RTL``),
    or None when it asks for none."""
    kind = msg.get_type()
    if kind == "SET_MODE":
        return flavor_mode_name(flavor, int(msg.custom_mode))
    if kind not in _COMMANDS:
        return None
    command = int(msg.command)
    if command == M.MAV_CMD_DO_SET_MODE:
        if flavor == "px4":  # param2 the main mode, param3 the sub mode (PX4's commander)
            return flavor_mode_name(flavor, px4_custom_mode(int(msg.param2), int(msg.param3)))
        return flavor_mode_name(flavor, int(msg.param2))
    if command in _MODE_COMMANDS:
        return MISSION_MODES[flavor][_MODE_COMMANDS[command]]
    if command == M.MAV_CMD_NAV_LOITER_UNLIM:
        return _LOITER[flavor]
    return None
