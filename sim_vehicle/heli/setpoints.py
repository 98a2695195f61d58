"""SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT decoded as the autopilots read them.

type_mask bits say which fields to ignore (POSITION_TARGET_TYPEMASK): 1, 2, 4 position;
8, 16, 32 velocity; 64, 128, 256 acceleration; 512 force; 1024 yaw; 2048 yaw rate. Positions,
velocities and accelerations become the simulator's local frame (north, east, up from home).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from protocol.geodesy import flat_earth_offset

IGNORE_POS, IGNORE_VEL, IGNORE_ACC = 0x7, 0x38, 0x1C0
IGNORE_YAW, IGNORE_YAW_RATE = 0x400, 0x800

FRAME_LOCAL_NED, FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED, FRAME_BODY_OFFSET_NED = 1, 7, 8, 9
FRAME_GLOBAL, FRAME_GLOBAL_REL, FRAME_GLOBAL_INT, FRAME_GLOBAL_REL_INT = 0, 3, 5, 6
FRAME_GLOBAL_TERRAIN, FRAME_GLOBAL_TERRAIN_INT = 10, 11


class SetpointError(ValueError):
    """A set-point the autopilot cannot take (frame or mask not supported)."""


@dataclass(frozen=True, slots=True)
class Setpoint:
    """A decoded set-point in the local frame; ``None`` for what the mask ignores."""

    time_s: float
    pos_neu_m: tuple[float, float, float] | None
    vel_neu_m_s: tuple[float, float, float] | None
    acc_neu_m_s2: tuple[float, float, float] | None
    yaw_rad: float | None
    yaw_rate_rad_s: float | None


Vec = tuple[float, float, float]


def _parts(m: Any) -> tuple[Vec | None, Vec | None, float | None, float | None]:
    """Velocity, acceleration (NED to north/east/up), yaw and yaw rate of either
    SET_POSITION_TARGET message, each None where the type_mask ignores it."""
    mask = m.type_mask
    vel = None if mask & IGNORE_VEL == IGNORE_VEL else (m.vx, m.vy, -m.vz)
    acc = None if mask & IGNORE_ACC == IGNORE_ACC or mask & 0x200 else (m.afx, m.afy, -m.afz)
    yaw = None if mask & IGNORE_YAW else m.yaw
    rate = None if mask & IGNORE_YAW_RATE else m.yaw_rate
    return vel, acc, yaw, rate


def _rotate(n: float, e: float, yaw: float) -> tuple[float, float]:
    c, s = math.cos(yaw), math.sin(yaw)
    return n * c - e * s, n * s + e * c


def from_local_ned(msg: Any, now: float, here: tuple[float, float, float],
                   yaw_now: float) -> Setpoint:  # fmt: skip
    """SET_POSITION_TARGET_LOCAL_NED; ``here`` is the vehicle's (north, east, up)."""
    m = msg
    frame, mask = m.coordinate_frame, m.type_mask
    vel, acc, yaw, rate = _parts(m)
    pos = None
    if mask & IGNORE_POS != IGNORE_POS:
        x, y, z = m.x, m.y, m.z
        if frame == FRAME_LOCAL_NED:
            pos = (x, y, -z)
        elif frame == FRAME_LOCAL_OFFSET_NED:
            pos = (here[0] + x, here[1] + y, here[2] - z)
        elif frame in (FRAME_BODY_NED, FRAME_BODY_OFFSET_NED):
            dn, de = _rotate(x, y, yaw_now)
            pos = (here[0] + dn, here[1] + de, here[2] - z)
        else:
            raise SetpointError(f"coordinate_frame {frame} not supported for local set-points")
    if frame in (FRAME_BODY_NED, FRAME_BODY_OFFSET_NED) and vel is not None:
        vn, ve = _rotate(vel[0], vel[1], yaw_now)
        vel = (vn, ve, vel[2])
    return Setpoint(now, pos, vel, acc, yaw, rate)


def from_global_int(msg: Any, now: float, home: tuple[float, float, float]) -> Setpoint:
    """SET_POSITION_TARGET_GLOBAL_INT; ``home`` is (lat_deg, lon_deg, alt_m AMSL)."""
    m = msg
    frame, mask = m.coordinate_frame, m.type_mask
    vel, acc, yaw, rate = _parts(m)
    pos = None
    if mask & IGNORE_POS != IGNORE_POS:
        # lat_int and lon_int are degE7 whatever the frame (ArduPilot takes the non-_INT
        # frame numbers in this message too, with the same scaling).
        lat, lon = m.lat_int * 1e-7, m.lon_int * 1e-7
        alt = float(m.alt)
        if frame in (FRAME_GLOBAL, FRAME_GLOBAL_INT):
            up = alt - home[2]
        elif frame in (FRAME_GLOBAL_REL, FRAME_GLOBAL_REL_INT, FRAME_GLOBAL_TERRAIN,
                       FRAME_GLOBAL_TERRAIN_INT):  # fmt: skip
            up = alt  # flat terrain at home height: terrain-relative is home-relative
        else:
            raise SetpointError(f"coordinate_frame {frame} not supported for global set-points")
        n, e = flat_earth_offset(home[0], home[1], lat, lon)
        pos = (n, e, up)
    return Setpoint(now, pos, vel, acc, yaw, rate)
