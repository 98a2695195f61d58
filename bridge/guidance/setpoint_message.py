"""Set-points as SET_POSITION_TARGET_GLOBAL_INT, in the frame and type_mask each autopilot takes.

- ArduPilot Copter GUIDED (ardupilot.org/dev/docs/copter-commands-in-guided-mode.html): the
  message takes MAV_FRAME_GLOBAL_INT (altitude above mean sea level),
  MAV_FRAME_GLOBAL_RELATIVE_ALT_INT or MAV_FRAME_GLOBAL_TERRAIN_ALT_INT; "Use Pos+Vel" is
  0x0DC0, and we clear the yaw bit of it to send a yaw too. Position targets persist; velocity
  targets time out after 3 s, so the stream is what keeps the feed-forward alive.
- PX4 OFFBOARD (docs.px4.io, flight_modes/offboard): SET_POSITION_TARGET_GLOBAL_INT with a
  position, optionally a velocity as feed-forward ("added to the output of the position
  controller"); the set-points must stream at more than 2 Hz before the mode is entered and
  while in it (the "proof of life"; COM_OF_LOSS_T, COM_OBL_RC_ACT). The docs name
  MAV_FRAME_GLOBAL, but PX4's receiver (mavlink_receiver.cpp,
  handle_message_set_position_target_global_int) takes MAV_FRAME_GLOBAL_INT (AMSL),
  GLOBAL_RELATIVE_ALT_INT and GLOBAL_TERRAIN_ALT_INT and rejects any other frame, and the
  MAVLink spec now treats GLOBAL_INT as a synonym of GLOBAL: so MAV_FRAME_GLOBAL_INT it is.

Both get position + velocity + yaw, with acceleration and yaw rate ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Literal

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance.setpoint import SetPoint

Flavor = Literal["ardupilot", "px4"]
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
