"""The one output adapter: mission commands to pymavlink messages.

``CommandEncoder(mav, flavor).encode(command, now)`` returns the messages to send
(``msg.pack(mav)`` gives their bytes); ``Record`` gives none. Commands go as COMMAND_LONG:
SET_MESSAGE_INTERVAL for streams (ArduPilot sends none until asked), DO_SET_MODE with each
autopilot's custom mode (``bridge.modes.MISSION_MODES``: hold is ArduCopter's BRAKE, PX4's
AUTO.LOITER), COMPONENT_ARM_DISARM, DO_AUX_FUNCTION function 32 for the heli motor
interlock (param2 0 low, 2 high), NAV_TAKEOFF (ArduPilot: height above home; PX4: altitude
above mean sea level), DO_GRIPPER, NAV_LAND and NAV_RETURN_TO_LAUNCH; a parameter is read with
PARAM_REQUEST_READ by name (index -1). Set-points go through
``bridge.guidance.setpoint_message``.
"""

from __future__ import annotations

from typing import Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance.setpoint_message import check_flavor, encode_setpoint
from bridge.mission.commands import (
    Arm,
    Command,
    Disarm,
    FlightMode,
    Gripper,
    Land,
    MotorInterlock,
    ReadParam,
    Record,
    RequestStreams,
    ReturnHome,
    SendSetPoint,
    SetMode,
    Takeoff,
)
from bridge.modes import MISSION_MODE_NUMBERS, px4_split

MOTOR_INTERLOCK_AUX: Final = 32
NAN: Final = float("nan")
Params = tuple[float, float, float, float, float, float, float]


class CommandEncoder:
    """Turns the mission's typed commands into MAVLink messages for one vehicle."""

    def __init__(
        self,
        mav: mavlink.MAVLink,
        flavor: str,
        target_system: int = 1,
        target_component: int = 1,
        boot_time_s: float = 0.0,
    ) -> None:
        self.mav = mav
        self.flavor = check_flavor(flavor)
        self.target_system = target_system
        self.target_component = target_component
        self.boot_time_s = boot_time_s

    def encode(self, cmd: Command, now: float) -> list[mavlink.MAVLink_message]:
        """The messages that carry ``cmd`` (none for a ``Record``)."""
        match cmd:
            case SendSetPoint():
                ms = int(max(now - self.boot_time_s, 0.0) * 1000.0)
                return [
                    encode_setpoint(
                        self.mav,
                        cmd.setpoint,
                        self.flavor,
                        self.target_system,
                        self.target_component,
                        ms,
                    )
                ]
            case RequestStreams():
                return [self._interval(name, hz) for name, hz in cmd.streams]
            case SetMode():
                return [self._long(mavlink.MAV_CMD_DO_SET_MODE, self._mode_params(cmd.mode))]
            case ReadParam():
                name = cmd.name.encode("ascii")
                return [
                    self.mav.param_request_read_encode(
                        self.target_system, self.target_component, name, -1
                    )
                ]
            case Record():
                return []
        return [self._simple(cmd)]

    def heartbeat(self) -> mavlink.MAVLink_message:
        """The ground station's own HEARTBEAT, to send at 1 Hz.

        Both autopilots watch for it: ArduPilot's GCS failsafe (FS_GCS_ENABLE, FS_GCS_TIMEOUT)
        and PX4's data-link loss (NAV_DLL_ACT) trigger when it stops.
        """
        return self.mav.heartbeat_encode(
            mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE
        )

    def _simple(self, cmd: Command) -> mavlink.MAVLink_message:
        p: Params
        match cmd:
            case Arm():
                return self._long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0))
            case Disarm():
                return self._long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0, 0, 0, 0, 0, 0, 0))
            case MotorInterlock():
                p = (MOTOR_INTERLOCK_AUX, 2 if cmd.enabled else 0, 0, 0, 0, 0, 0)
                return self._long(mavlink.MAV_CMD_DO_AUX_FUNCTION, p)
            case Takeoff():
                alt = cmd.alt_m if self.flavor == "ardupilot" else cmd.alt_amsl_m
                p = (0, 0, 0, NAN, NAN, NAN, alt)
                return self._long(mavlink.MAV_CMD_NAV_TAKEOFF, p)
            case Gripper():
                action = mavlink.GRIPPER_ACTION_GRAB if cmd.grab else mavlink.GRIPPER_ACTION_RELEASE
                return self._long(mavlink.MAV_CMD_DO_GRIPPER, (1, action, 0, 0, 0, 0, 0))
            case Land():
                return self._long(mavlink.MAV_CMD_NAV_LAND, (0, 0, 0, NAN, NAN, NAN, NAN))
            case ReturnHome():
                return self._long(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, (0, 0, 0, 0, 0, 0, 0))
        raise TypeError(f"not a mission command: {cmd!r}")

    def _mode_params(self, mode: FlightMode) -> Params:
        flag = float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        number = MISSION_MODE_NUMBERS[self.flavor][mode]
        if self.flavor == "ardupilot":
            return (flag, number, 0, 0, 0, 0, 0)
        main, sub = px4_split(number)
        return (flag, main, sub, 0, 0, 0, 0)

    def _interval(self, name: str, hz: float) -> mavlink.MAVLink_message:
        msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}", None)
        if msg_id is None:
            raise ValueError(f"unknown MAVLink message {name!r}")
        interval_us = -1.0 if hz <= 0 else 1e6 / hz
        return self._long(
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (msg_id, interval_us, 0, 0, 0, 0, 0)
        )

    def _long(self, command: int, p: Params) -> mavlink.MAVLink_message:
        return self.mav.command_long_encode(
            self.target_system, self.target_component, command, 0, *p
        )
