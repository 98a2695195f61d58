"""The pilot's pymavlink side: mission commands as MAVLink, onto the station's vehicle link.

``CommandEncoder(mav, flavor).encode(command, now)`` gives the messages for a mission command
(``Record`` gives none): COMMAND_LONG for SET_MESSAGE_INTERVAL (ArduPilot streams nothing until
asked), DO_SET_MODE with each autopilot's custom mode (``bridge.modes.MISSION_MODES``),
COMPONENT_ARM_DISARM, DO_AUX_FUNCTION 32 for the heli's motor interlock (param2 0 low, 2 high),
NAV_TAKEOFF (ArduPilot: height above home; PX4: above mean sea level), DO_GRIPPER, NAV_LAND and
NAV_RETURN_TO_LAUNCH; PARAM_REQUEST_READ by name and PARAM_SET (``bridge.param_wire``);
set-points as SET_POSITION_TARGET_GLOBAL_INT (``encode_setpoint``). ``pack_next`` packs a
message with the link's next sequence number.
``MavlinkSide(station, link, mav, ...)`` encodes each command and sends it on the link. In follow
mode (``control="follow"``) the set-points go out as FOLLOW_TARGET (and the beacon, and PX4's
height) through ``bridge.follow.FollowEncoder``, and the follow parameters are written before
every request for the follow mode. With a signing key, everything packed on ``mav`` is signed
(``bridge.signing.sign_outgoing``), the vehicle link's parser accepts only frames signed with
the same key (a MAVLink 1 frame is refused), and ``tick(now)`` (1 Hz) keeps the signing
timestamp level with the wall clock and returns the ``SigningWatch``'s line when it changes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.follow import Flavor, FollowConfig, FollowEncoder
from bridge.guidance.setpoint import SetPoint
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
    WriteParam,
)
from bridge.modes import MISSION_MODE_NUMBERS, px4_split
from bridge.param_wire import to_wire
from bridge.signing import SigningWatch, advance_timestamp, sign_outgoing
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import Station

COMMANDS = ("COMMAND_LONG", "COMMAND_INT")


class MavlinkSide:
    """Commands out on one vehicle link, signed or not, as set-points or follow targets."""

    def __init__(
        self,
        station: Station,
        link: str,
        mav: mavlink.MAVLink,
        flavor: str,
        follow: bool = False,
        beacon: bool = False,
        signing_key: bytes | None = None,
    ) -> None:
        self.station = station
        self.link = link
        self.mav = mav
        self.flavor = flavor
        self.encoder = CommandEncoder(mav, flavor)
        self.follow = follow
        self.beacon = beacon
        self.follow_encoder: FollowEncoder | None = None
        self.sent: dict[str, int] = {}
        self.send_failures = 0
        self._sender: Callable[[bytes], bool] | None = None
        self.signing = signing_key is not None
        self.watch = SigningWatch(signing=self.signing)
        self.parser: MavlinkParser | None = None
        self._problem: str | None = None
        if link in station.links:
            parser = station.decoder(link)
            self.parser = parser if isinstance(parser, MavlinkParser) else None
        if signing_key is not None:
            sign_outgoing(mav, signing_key)
            if self.parser is None:
                raise ValueError(f"link {link!r} is not a MAVLink vehicle link: cannot sign it")
            self.parser.require_signing(signing_key)

    def start(self, now: float) -> None:
        self.encoder.boot_time_s = now

    def target(self, system: int, component: int) -> None:
        self.encoder.target_system = system
        self.encoder.target_component = component

    def send(self, cmd: Command, now: float, home_alt_m: float | None) -> None:
        """Send one mission command (``home_alt_m``: the take-off point's, for follow mode)."""
        if self.follow and isinstance(cmd, SendSetPoint | SetMode):
            messages = self._follow_messages(cmd, now, home_alt_m)
        else:
            messages = self.encoder.encode(cmd, now)
        for msg in messages:
            self.send_message(msg, now)

    def _follow_messages(
        self, cmd: SendSetPoint | SetMode, now: float, home_alt_m: float | None
    ) -> list[Any]:
        enc = self._follower(home_alt_m)
        if isinstance(cmd, SetMode):
            setup = enc.setup(self.encoder.target_system) if cmd.mode == "follow" and enc else []
            return [*setup, *self.encoder.encode(cmd, now)]
        if enc is None:
            return []  # no home yet: nothing to follow (set-points begin after take-off)
        return enc.messages(cmd.setpoint)

    def _follower(self, home_alt_m: float | None) -> FollowEncoder | None:
        if self.follow_encoder is None and home_alt_m is not None:
            flavor: Flavor = "px4" if self.flavor == "px4" else "ardupilot"
            cfg = FollowConfig(flavor, home_alt_m, beacon=self.beacon,
                               target_component=self.encoder.target_component)  # fmt: skip
            self.follow_encoder = FollowEncoder(self.mav, cfg, self.encoder.boot_time_s)
        if self.follow_encoder is not None:
            self.follow_encoder.target_system = self.encoder.target_system
        return self.follow_encoder

    def send_message(self, msg: mavlink.MAVLink_message, now: float) -> None:
        name = msg.get_type()
        if self._sender is None:
            self._sender = self.station.sender(self.link)
        if self._sender(pack_next(msg, self.mav)):
            self.sent[name] = self.sent.get(name, 0) + 1
            if name in COMMANDS:
                self.watch.command_sent(now)
        else:
            self.send_failures += 1

    def heartbeat(self, now: float) -> None:
        self.send_message(self.encoder.heartbeat(), now)

    def tick(self, now: float) -> str | None:
        """Once a second: the signing watch's line when it is new (None otherwise)."""
        if self.signing:
            advance_timestamp(self.mav)
        if self.parser is None:
            return None
        ours = (self.mav.srcSystem, self.mav.srcComponent)
        line = self.watch.observe(self.parser.signing_counts(ours), now)
        if line == self._problem:
            return None
        self._problem = line
        return line

    def problem(self) -> str | None:
        return self._problem


# Mission commands as pymavlink messages (``CommandEncoder``), set-points as
# SET_POSITION_TARGET_GLOBAL_INT (``encode_setpoint``), and ``pack_next``.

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
                ts, tc = self.target_system, self.target_component
                return [encode_setpoint(self.mav, cmd.setpoint, self.flavor, ts, tc, ms)]
            case RequestStreams():
                return [self._interval(name, hz) for name, hz in cmd.streams]
            case SetMode():
                return [self._long(mavlink.MAV_CMD_DO_SET_MODE, self._mode_params(cmd.mode))]
            case ReadParam() | WriteParam():
                return [self._param(cmd)]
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

    def _param(self, cmd: ReadParam | WriteParam) -> mavlink.MAVLink_message:
        name, ts, tc = cmd.name.encode("ascii"), self.target_system, self.target_component
        if isinstance(cmd, ReadParam):
            return self.mav.param_request_read_encode(ts, tc, name, -1)
        return self.mav.param_set_encode(
            ts, tc, name, *to_wire(cmd.value, cmd.integer, self.flavor)
        )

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


# Set-points as SET_POSITION_TARGET_GLOBAL_INT, in the frame and type_mask each autopilot takes.
#
# - ArduPilot Copter GUIDED (ardupilot.org/dev/docs/copter-commands-in-guided-mode.html): the
# message takes MAV_FRAME_GLOBAL_INT (altitude above mean sea level),
# MAV_FRAME_GLOBAL_RELATIVE_ALT_INT or MAV_FRAME_GLOBAL_TERRAIN_ALT_INT; "Use Pos+Vel" is
# 0x0DC0, and we clear the yaw bit of it to send a yaw too. Position targets persist; velocity
# targets time out after 3 s, so the stream is what keeps the feed-forward alive.
# - PX4 OFFBOARD (docs.px4.io, flight_modes/offboard): SET_POSITION_TARGET_GLOBAL_INT with a
# position, optionally a velocity as feed-forward ("added to the output of the position
# controller"); the set-points must stream at more than 2 Hz before the mode is entered and
# while in it (the "proof of life"; COM_OF_LOSS_T, COM_OBL_RC_ACT). The docs name
# MAV_FRAME_GLOBAL, but PX4's receiver (mavlink_receiver.cpp,
# handle_message_set_position_target_global_int) takes MAV_FRAME_GLOBAL_INT (AMSL),
# GLOBAL_RELATIVE_ALT_INT and GLOBAL_TERRAIN_ALT_INT and rejects any other frame, and the
# MAVLink spec now treats GLOBAL_INT as a synonym of GLOBAL: so MAV_FRAME_GLOBAL_INT it is.
#
# Both get position + velocity + yaw, with acceleration and yaw rate ignored.

FLAVORS: Final[tuple[Flavor, ...]] = ("ardupilot", "px4")

#: Ignore acceleration (all three axes) and yaw rate: use position, velocity and yaw.
TYPE_MASK_POS_VEL_YAW: Final = (
    mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
assert TYPE_MASK_POS_VEL_YAW == 0x09C0

#: Frame of the altitude, per autopilot: both take it above mean sea level.
FRAME: Final[dict[str, int]] = {
    "ardupilot": mavlink.MAV_FRAME_GLOBAL_INT,
    "px4": mavlink.MAV_FRAME_GLOBAL_INT,
}
TYPE_MASK: Final[dict[str, int]] = {
    "ardupilot": TYPE_MASK_POS_VEL_YAW,
    "px4": TYPE_MASK_POS_VEL_YAW,
}


@dataclass(frozen=True, slots=True)
class SetPointFields:
    """The wire fields of one SET_POSITION_TARGET_GLOBAL_INT, before packing."""

    coordinate_frame: int
    type_mask: int
    lat_int: int
    lon_int: int
    alt: float
    vx: float
    vy: float
    vz: float
    yaw: float


def check_flavor(flavor: str) -> Flavor:
    """The flavour, or ValueError naming the accepted ones."""
    if flavor == "ardupilot":
        return "ardupilot"
    if flavor == "px4":
        return "px4"
    raise ValueError(f"unknown autopilot flavour {flavor!r} (ardupilot or px4)")


def yaw_rad(yaw_deg: float) -> float:
    """A heading in degrees as MAVLink's yaw: radians, clockwise from north, in [-pi, pi)."""
    return (math.radians(yaw_deg) + math.pi) % (2.0 * math.pi) - math.pi


def setpoint_fields(sp: SetPoint, flavor: str) -> SetPointFields:
    """The fields for ``sp`` in the frame and type_mask ``flavor`` documents."""
    f = check_flavor(flavor)
    for name in ("lat_deg", "lon_deg", "alt_m", "v_north_m_s", "v_east_m_s", "v_down_m_s"):
        if not math.isfinite(getattr(sp, name)):
            raise ValueError(f"set-point {name} is not finite")
    return SetPointFields(
        FRAME[f],
        TYPE_MASK[f],
        round(sp.lat_deg * 1e7),
        round(sp.lon_deg * 1e7),
        sp.alt_m,
        sp.v_north_m_s,
        sp.v_east_m_s,
        sp.v_down_m_s,
        yaw_rad(sp.yaw_deg),
    )


def encode_setpoint(
    mav: mavlink.MAVLink,
    sp: SetPoint,
    flavor: str,
    target_system: int,
    target_component: int,
    time_boot_ms: int,
) -> mavlink.MAVLink_set_position_target_global_int_message:
    """The message for ``sp``; ``msg.pack(mav)`` gives its bytes."""
    f = setpoint_fields(sp, flavor)
    return mav.set_position_target_global_int_encode(
        time_boot_ms & 0xFFFFFFFF,
        target_system,
        target_component,
        f.coordinate_frame,
        f.type_mask,
        f.lat_int,
        f.lon_int,
        f.alt,
        f.vx,
        f.vy,
        f.vz,
        0.0,
        0.0,
        0.0,
        f.yaw,
        0.0,
    )


# Packing MAVLink messages without ``MAVLink.send``: the sequence number must still advance.


def pack_next(msg: Any, mav: Any) -> bytes:
    """``msg`` packed with ``mav``'s sequence number, which then advances, as ``send`` does.

    pymavlink's ``pack`` alone stamps every message with the same ``mav.seq``; a receiver then
    counts 255 lost messages between each two (MAVLink loss is read from the sequence).
    """
    buf: bytes = msg.pack(mav)
    mav.seq = (mav.seq + 1) % 256
    return buf
