"""The vehicle's outgoing MAVLink messages, built from its true state (no sensor noise)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import flat_earth_point
from sim_vehicle.gps import sim_unix_usec

if TYPE_CHECKING:
    from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
SENSORS = (
    M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | M.MAV_SYS_STATUS_SENSOR_3D_MAG | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_GPS | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | M.MAV_SYS_STATUS_AHRS
)  # fmt: skip
EKF_READY = (
    M.EKF_ATTITUDE | M.EKF_VELOCITY_HORIZ | M.EKF_VELOCITY_VERT | M.EKF_POS_HORIZ_REL
    | M.EKF_POS_HORIZ_ABS | M.EKF_POS_VERT_ABS | M.EKF_PRED_POS_HORIZ_REL
    | M.EKF_PRED_POS_HORIZ_ABS
)  # fmt: skip
CAPABILITIES = (
    M.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
)  # fmt: skip
VERSION = {"ardupilot": (4, 5, 7), "px4": (1, 15, 2)}


def _ms(now: float, v: SimVehicle) -> int:
    return int((now - v.boot_s) * 1000.0) & 0xFFFFFFFF


def position(v: SimVehicle) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m AMSL) of the helicopter."""
    d = v.flight.dyn
    lat, lon = flat_earth_point(v.home[0], v.home[1], d.n, d.e)
    return lat, lon, v.home[2] + d.u


def heartbeat(v: SimVehicle, now: float) -> Any:
    base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
    if v.flight.behaviour in ("guided", "offboard", "takeoff", "land", "rtl", "hold", "follow"):
        base |= M.MAV_MODE_FLAG_GUIDED_ENABLED
    if v.flight.armed:
        base |= M.MAV_MODE_FLAG_SAFETY_ARMED
    state = M.MAV_STATE_ACTIVE if v.flight.armed else M.MAV_STATE_STANDBY
    if v.failsafe:
        state = M.MAV_STATE_CRITICAL
    autopilot = M.MAV_AUTOPILOT_ARDUPILOTMEGA if v.flavor == "ardupilot" else M.MAV_AUTOPILOT_PX4
    return v.mav.heartbeat_encode(M.MAV_TYPE_HELICOPTER, autopilot, base, v.custom_mode, state)


def global_position_int(v: SimVehicle, now: float) -> Any:
    d = v.flight.dyn
    lat, lon, alt = position(v)
    hdg = int(math.degrees(d.yaw) % 360.0 * 100.0)
    return v.mav.global_position_int_encode(
        _ms(now, v), round(lat * 1e7), round(lon * 1e7), round(alt * 1000), round(d.u * 1000),
        round(d.vn * 100), round(d.ve * 100), round(-d.vu * 100), hdg,
    )  # fmt: skip


def local_position_ned(v: SimVehicle, now: float) -> Any:
    d = v.flight.dyn
    return v.mav.local_position_ned_encode(_ms(now, v), d.n, d.e, -d.u, d.vn, d.ve, -d.vu)


def attitude(v: SimVehicle, now: float) -> Any:
    d = v.flight.dyn
    return v.mav.attitude_encode(_ms(now, v), d.roll, d.pitch, d.yaw, d.p, d.q, d.r)


def simstate(v: SimVehicle, now: float) -> Any:
    """The simulator's true state, as ArduPilot's SITL sends it (no accelerations here)."""
    d = v.flight.dyn
    lat, lon, _ = position(v)
    return v.mav.simstate_encode(
        d.roll, d.pitch, d.yaw, 0.0, 0.0, 0.0, d.p, d.q, d.r, round(lat * 1e7), round(lon * 1e7)
    )


def gps_raw_int(v: SimVehicle, now: float) -> Any:
    d = v.flight.dyn
    lat, lon, alt = position(v)
    ready = v.gps_ready(now)
    fix = M.GPS_FIX_TYPE_3D_FIX if ready else M.GPS_FIX_TYPE_NO_FIX
    speed = math.hypot(d.vn, d.ve)
    cog = int(math.degrees(math.atan2(d.ve, d.vn)) % 360.0 * 100.0) if speed > 0.2 else 65535
    return v.mav.gps_raw_int_encode(
        int((now - v.boot_s) * 1e6), fix, round(lat * 1e7) if ready else 0,
        round(lon * 1e7) if ready else 0, round(alt * 1000) if ready else 0,
        80 if ready else 9999, 120 if ready else 9999, round(speed * 100), cog,
        14 if ready else 3, 0, 300 if ready else 0, 500 if ready else 0,
    )  # fmt: skip


def sys_status(v: SimVehicle, now: float) -> Any:
    health = SENSORS if v.gps_ready(now) else SENSORS & ~M.MAV_SYS_STATUS_SENSOR_GPS
    if v.prearm_failure(now) is None:
        health |= M.MAV_SYS_STATUS_PREARM_CHECK
    # The geofence as ArduPilot reports it: present, enabled while the fence is on, healthy
    # until breached (MAVProxy's fence module announces each change).
    fence = M.MAV_SYS_STATUS_GEOFENCE
    present = SENSORS | M.MAV_SYS_STATUS_PREARM_CHECK | fence
    enabled = present if v.failsafes.fence_enabled() else present & ~fence
    if not v.failsafes.fence_breached:
        health |= fence
    volts, amps, remaining = v.battery(now)
    return v.mav.sys_status_encode(
        present, enabled, health, 250, round(volts * 1000), round(amps * 100), remaining,
        0, 0, 0, 0, 0, 0,
    )  # fmt: skip


def extended_sys_state(v: SimVehicle, now: float) -> Any:
    d = v.flight.dyn
    if d.on_ground:
        state = M.MAV_LANDED_STATE_ON_GROUND
    elif v.flight.behaviour == "land" or (
        v.flight.rtl_phase == "land" and v.flight.behaviour == "rtl"
    ):
        state = M.MAV_LANDED_STATE_LANDING
    elif v.flight.takeoff_up_m is not None:
        state = M.MAV_LANDED_STATE_TAKEOFF
    else:
        state = M.MAV_LANDED_STATE_IN_AIR
    return v.mav.extended_sys_state_encode(M.MAV_VTOL_STATE_UNDEFINED, state)


def home_position(v: SimVehicle, now: float) -> Any:
    lat, lon, alt = v.home
    return v.mav.home_position_encode(
        round(lat * 1e7),
        round(lon * 1e7),
        round(alt * 1000),
        0.0,
        0.0,
        0.0,
        (math.nan,) * 4,
        0.0,
        0.0,
        0.0,
        int((now - v.boot_s) * 1e6),
    )  # fmt: skip  (q NaN, "unknown": what ArduPilot's SITL sends)


def vfr_hud(v: SimVehicle, now: float) -> Any:
    d = v.flight.dyn
    wn, we, _ = d.wind.velocity()
    air = math.hypot(d.vn - wn, d.ve - we)
    hdg = int(math.degrees(d.yaw) % 360.0)
    return v.mav.vfr_hud_encode(
        air, math.hypot(d.vn, d.ve), hdg, round(d.collective * 100), v.home[2] + d.u, d.vu
    )


def battery_status(v: SimVehicle, now: float) -> Any:
    volts, amps, remaining = v.battery(now)
    cells = [round(volts * 1000 / 6)] * 6 + [65535] * 4
    return v.mav.battery_status_encode(
        0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 2500, cells, round(amps * 100),
        round(v.consumed_mah(now)), -1, remaining,
    )  # fmt: skip


def ekf_status_report(v: SimVehicle, now: float) -> Any:
    if now - v.boot_s < 1.0:
        flags = M.EKF_UNINITIALIZED
    elif v.gps_ready(now):
        flags = EKF_READY
    else:
        flags = M.EKF_ATTITUDE | M.EKF_VELOCITY_VERT | M.EKF_CONST_POS_MODE
    return v.mav.ekf_status_report_encode(flags, 0.02, 0.01, 0.01, 0.02, 0.0)


def system_time(v: SimVehicle, now: float) -> Any:
    """UTC from the simulated world's GPS time: the autopilot's clock, GPS-disciplined."""
    return v.mav.system_time_encode(sim_unix_usec(now), _ms(now, v))


def autopilot_version(v: SimVehicle, now: float) -> Any:
    major, minor, patch = VERSION[v.flavor]
    sw = (major << 24) | (minor << 16) | (patch << 8) | M.FIRMWARE_VERSION_TYPE_OFFICIAL
    caps = CAPABILITIES | (
        M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        if v.flavor == "ardupilot"
        else M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    )
    return v.mav.autopilot_version_encode(
        caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0x1209, 0x5741, 0x4445434B48414E44,
    )  # fmt: skip


BUILDERS: dict[int, Any] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_ned,
    M.MAVLINK_MSG_ID_ATTITUDE: attitude,
    M.MAVLINK_MSG_ID_SIMSTATE: simstate,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    M.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: extended_sys_state,
    M.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    M.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: battery_status,
    M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: ekf_status_report,
    M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: autopilot_version,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
}
