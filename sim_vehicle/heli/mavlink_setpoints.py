"""Set-points and follow targets as each autopilot takes them.

ArduPilot takes SET_POSITION_TARGET_* only in GUIDED; PX4 takes them in any mode (they are the
offboard proof of life) and flies them in OFFBOARD. FOLLOW_TARGET (and, for ArduPilot,
GLOBAL_POSITION_INT) feeds the follow modes: ArduPilot takes its lead's only (FOLL_SYSID, or the
first sender with 0; ``sim_vehicle.heli.follow``), the altitude by FOLL_ALT_TYPE, and uses every
message with
its position, velocity and timestamp (the sender's clock mapped onto ours by the smallest
observed offset, as AP_Follow's jitter correction does); PX4's follow mode takes a new target
position at most every 500 ms.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import flat_earth_offset
from sim_vehicle.heli import modes
from sim_vehicle.heli.flight import Lead
from sim_vehicle.heli.setpoints import SetpointError, from_global_int, from_local_ned

if TYPE_CHECKING:
    from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
PX4_FOLLOW_MIN_INTERVAL_S = 0.5
FOLLOW_CAP_POS, FOLLOW_CAP_VEL, FOLLOW_CAP_ATT = 1, 2, 8


def _for_us(v: SimVehicle, msg: Any) -> bool:
    return msg.target_system in (0, v.mav.srcSystem)


def on_setpoint(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    if not _for_us(v, msg):
        return []
    f = v.flight
    if v.flavor == "ardupilot" and f.behaviour != modes.GUIDED:
        return []
    d = f.dyn
    try:
        if msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            sp = from_local_ned(msg, now, (d.n, d.e, d.u), d.yaw)
        else:
            sp = from_global_int(msg, now, v.home)
    except SetpointError as exc:
        v.say(str(exc), M.MAV_SEVERITY_WARNING)
        return []
    v.failsafes.setpoint_received(now)
    if f.behaviour in (modes.GUIDED, modes.OFFBOARD) or v.flavor == "px4":
        f.setpoint = sp
    return []


class StampClock:
    """Maps a sender's millisecond timestamps onto our clock by the smallest offset seen."""

    def __init__(self) -> None:
        self.offset_s: float | None = None

    def local(self, stamp_ms: int, now: float) -> float:
        off = now - stamp_ms / 1000.0
        if self.offset_s is None or off < self.offset_s or off - self.offset_s > 5.0:
            self.offset_s = off
        return stamp_ms / 1000.0 + self.offset_s


def _lead(v: SimVehicle, lat: float, lon: float, up_m: float, vel: tuple[float, float, float],
          time_s: float, heading_deg: float | None = None) -> Lead:  # fmt: skip
    """The lead in the local frame; ``up_m`` already above home."""
    n, e = flat_earth_offset(v.home[0], v.home[1], lat, lon)
    return Lead(time_s, n, e, up_m, vel[0], vel[1], vel[2], heading_deg)


def _is_lead(v: SimVehicle, msg: Any, now: float) -> bool:
    """ArduPilot takes a position from its lead only (``sim_vehicle.heli.follow``)."""
    if msg.lat == 0 and msg.lon == 0:
        return False
    return v.lead_filter.accepts(v.params, v.mav.srcSystem, msg.get_srcSystem(), now)


def on_follow_target(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    if not msg.est_capabilities & FOLLOW_CAP_POS:
        return []
    if v.flavor == "ardupilot" and not _is_lead(v, msg, now):
        return []
    vel = tuple(msg.vel) if msg.est_capabilities & FOLLOW_CAP_VEL else (0.0, 0.0, 0.0)
    lat, lon, up = msg.lat * 1e-7, msg.lon * 1e-7, msg.alt - v.home[2]  # alt: AMSL always
    f = v.flight
    if v.flavor == "px4":
        if f.lead is not None and now - f.lead.time_s < PX4_FOLLOW_MIN_INTERVAL_S:
            return []
        f.lead = _lead(v, lat, lon, up, (vel[0], vel[1], -vel[2]), now)
        return []
    heading = _q_heading_deg(msg.attitude_q) if msg.est_capabilities & FOLLOW_CAP_ATT else None
    t = v.follow_clock.local(msg.timestamp, now)
    f.lead = _lead(v, lat, lon, up, (vel[0], vel[1], -vel[2]), t, heading)
    return []


def on_beacon(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    """ArduPilot follows GLOBAL_POSITION_INT from its lead (FOLL_SYSID, or the first heard)."""
    if v.flavor != "ardupilot" or not _is_lead(v, msg, now):
        return []
    vel = (msg.vx / 100.0, msg.vy / 100.0, -msg.vz / 100.0)
    relative = v.params["FOLL_ALT_TYPE"] >= 1  # relative_alt above home, else alt AMSL
    up = msg.relative_alt / 1000.0 if relative else msg.alt / 1000.0 - v.home[2]
    heading = msg.hdg / 100.0 if msg.hdg <= 36000 else None  # UINT16_MAX: unknown
    t = v.beacon_clock.local(msg.time_boot_ms, now)
    v.flight.lead = _lead(v, msg.lat * 1e-7, msg.lon * 1e-7, up, vel, t, heading)
    return []


def _q_heading_deg(q: Any) -> float:
    w, x, y, z = (float(c) for c in q)
    return math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))) % 360.0
