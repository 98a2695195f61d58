"""Set-points and follow targets as each autopilot takes them.

ArduPilot takes SET_POSITION_TARGET_* only in GUIDED; PX4 takes them in any mode (they are the
offboard proof of life) and flies them in OFFBOARD. FOLLOW_TARGET (and, for ArduPilot,
GLOBAL_POSITION_INT from FOLL_SYSID) feeds the follow modes: ArduPilot uses every message with
its position, velocity and timestamp (the sender's clock mapped onto ours by the smallest
observed offset, as AP_Follow's jitter correction does); PX4's follow mode takes a new target
position at most every 500 ms.
"""

from __future__ import annotations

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
FOLLOW_CAP_POS, FOLLOW_CAP_VEL = 1, 2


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


def _lead(v: SimVehicle, lat: float, lon: float, alt_m: float, vel: tuple[float, float, float],
          time_s: float) -> Lead:  # fmt: skip
    n, e = flat_earth_offset(v.home[0], v.home[1], lat, lon)
    return Lead(time_s, n, e, alt_m - v.home[2], vel[0], vel[1], vel[2])


def on_follow_target(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    if not msg.est_capabilities & FOLLOW_CAP_POS:
        return []
    sysid = int(v.params["FOLL_SYSID"]) if v.flavor == "ardupilot" else 0
    if sysid and msg.get_srcSystem() != sysid:
        return []
    vel = tuple(msg.vel) if msg.est_capabilities & FOLLOW_CAP_VEL else (0.0, 0.0, 0.0)
    lat, lon = msg.lat * 1e-7, msg.lon * 1e-7
    f = v.flight
    if v.flavor == "px4":
        if f.lead is not None and now - f.lead.time_s < PX4_FOLLOW_MIN_INTERVAL_S:
            return []
        f.lead = _lead(v, lat, lon, msg.alt, (vel[0], vel[1], -vel[2]), now)
        return []
    t = v.follow_clock.local(msg.timestamp, now)
    f.lead = _lead(v, lat, lon, msg.alt, (vel[0], vel[1], -vel[2]), t)
    return []


def on_beacon(v: SimVehicle, msg: Any, now: float) -> list[Any]:
    """ArduPilot follows GLOBAL_POSITION_INT from FOLL_SYSID, when that is set."""
    if v.flavor != "ardupilot":
        return []
    sysid = int(v.params["FOLL_SYSID"])
    if not sysid or msg.get_srcSystem() != sysid:
        return []
    vel = (msg.vx / 100.0, msg.vy / 100.0, -msg.vz / 100.0)
    t = v.beacon_clock.local(msg.time_boot_ms, now)
    v.flight.lead = _lead(v, msg.lat * 1e-7, msg.lon * 1e-7, msg.alt / 1000.0, vel, t)
    return []
