"""Build MAVLink bytes with the generated dialect, as a vehicle would send them."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from protocol import Targets

MAV = mavlink2


class Sender:
    """One MAVLink sender (system, component) numbering its own messages."""

    def __init__(self, system: int = 1, component: int = 1) -> None:
        self.mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)

    def pack(self, msg: Any) -> bytes:
        data = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) % 256
        return data

    def heartbeat(
        self,
        custom_mode: int = 0,
        armed: bool = False,
        autopilot: int = mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mav_type: int = mavlink2.MAV_TYPE_HELICOPTER,
    ) -> bytes:
        base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if armed:
            base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        msg = self.mav.heartbeat_encode(
            mav_type, autopilot, base, custom_mode, mavlink2.MAV_STATE_ACTIVE
        )
        return self.pack(msg)

    def position(self, lat_deg: float, lon_deg: float, rel_alt_m: float) -> bytes:
        msg = self.mav.global_position_int_encode(
            1000, round(lat_deg * 1e7), round(lon_deg * 1e7), round((rel_alt_m + 30) * 1000),
            round(rel_alt_m * 1000), 150, -20, 5, 9000,
        )  # fmt: skip
        return self.pack(msg)


def targets(seq: int = 0) -> Targets:
    base = (32.0355716666667, 118.814568333333)
    points = tuple((base[0] + k * 1e-5, base[1] + k * 2e-5) for k in range(8))
    return Targets(points, 1.5, -0.25, 12.5, seq)
