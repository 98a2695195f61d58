"""Drive an unmodified autopilot's own follow mode: FOLLOW_TARGET (and a beacon) from set-points.

PX4's Follow Me (AUTO.FOLLOW_TARGET) and ArduPilot's FOLLOW fly towards a target that another
system reports. Here the target is the guidance's own set-point, the place the helicopter's
reference point must be for the hook to sit over the task's point at the phase's height, so
the follow offset is zero and the platform's turning (which swings the bucket points round its
antenna) never has to be expressed in the autopilot's offset frame:

- ArduPilot: FOLL_OFS_X/Y = 0 and FOLL_OFS_Z = -``ARDUPILOT_ABOVE_M`` (NED), FOLL_OFS_TYPE =
  0, FOLL_SYSID = our system id, FOLL_ALT_TYPE = 0 (the altitude sent is above mean sea
  level); the target is sent ``ARDUPILOT_ABOVE_M`` below the set-point, so the helicopter
  flies at the set-point and the phase's height follows with it. Not all three offsets 0:
  AP_Follow takes three zero offsets to mean "keep the separation you have" and sets them to
  where the vehicle is from the target on entering FOLLOW, which would keep the entry's error
  for the whole flight. ArduPilot uses
  each message's timestamp and velocity to extrapolate (AP_Follow), so the stamp is the moment
  the set-point refers to. ``beacon=True`` sends GLOBAL_POSITION_INT as well, which ArduPilot
  follows from FOLL_SYSID.
- PX4: FLW_TGT_DST = ``px4_distance_m``, at least ``PX4_MIN_DISTANCE_M`` (1 m, PX4's own
  minimum), and the target is sent that far ahead of the point along its course (the last
  course while it is slower than ``PX4_MOVING_M_S``), where PX4 puts the vehicle behind it
  with FLW_TGT_FA = 180; FLW_TGT_HT = the set-point's height above home, re-sent whenever the
  phase's height changes (PX4 flies FLW_TGT_HT above its home and ignores the target's
  altitude); FLW_TGT_RS = ``PX4_RESPONSIVENESS``. Not 0: PX4 takes FLW_TGT_DST 0 (its
  parameter's minimum is not enforced over MAVLink) and divides its orbit limits by it, so
  its orbit angle and desired position are NaN and it does not control its position at all
  (measured on PX4 SITL: follow_target_status orbit_angle_setpoint nan, the vehicle drifting
  near where it entered the mode, 24 m rms from the target). PX4 stamps each FOLLOW_TARGET
  with its arrival and fuses a position at most every 500 ms (its TargetEstimator).

Pure: ``FollowEncoder.messages(setpoint)`` returns pymavlink messages to pack and send;
``setup(target_system)`` the PARAM_SETs to send once before entering the mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal

from bridge.guidance.setpoint import SetPoint
from protocol.geodesy import flat_earth_point

Flavor = Literal["ardupilot", "px4"]
CAP_POS, CAP_VEL, CAP_ACCEL, CAP_ATT_RATES = 1, 2, 4, 8
FOLLOW_CAPS = CAP_POS | CAP_VEL
PX4_MOVING_M_S = 0.3  # below this the target's last course is kept
#: FLW_TGT_DST's least value (PX4's parameter minimum; 0 leaves PX4 without position control).
PX4_MIN_DISTANCE_M = 1.0
#: FLW_TGT_RS: PX4's target filter at its most responsive, which is its least value (PX4's
#: default; its position gain is 1 - RS, clamped to 0.1-1: 1 fuses no position at all, and on
#: PX4 SITL left the vehicle 17 m rms off the target). Written so a value set on the vehicle
#: for a phone's GPS does not smooth our target.
PX4_RESPONSIVENESS = 0.1
HEIGHT_RESEND_M = 0.1
REAL32 = 9  # MAV_PARAM_TYPE_REAL32
#: ArduPilot: the target goes this far below the set-point, FOLL_OFS_Z puts the helicopter back
#: up (an offset that is not all zero, which AP_Follow would replace by the separation).
ARDUPILOT_ABOVE_M = 1.0
IDENTITY_Q = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class FollowConfig:
    """How the follow target is sent: flavour, home altitude (PX4's height), options."""

    flavor: Flavor
    home_alt_m: float
    beacon: bool = False  # also GLOBAL_POSITION_INT (ArduPilot FOLL_SYSID)
    px4_distance_m: float = PX4_MIN_DISTANCE_M  # FLW_TGT_DST, at least PX4_MIN_DISTANCE_M
    target_component: int = 1


def _param(mav: Any, system: int, component: int, name: str, value: float) -> Any:
    return mav.param_set_encode(system, component, name.encode("ascii"), value, REAL32)


class FollowEncoder:
    """Turns set-points into the follow mode's target messages, on one MAVLink object."""

    def __init__(self, mav: Any, config: FollowConfig, boot_time_s: float = 0.0) -> None:
        self.mav = mav
        self.cfg = config
        self.boot_time_s = boot_time_s
        self.target_system = 1
        self._height_sent_m: float | None = None
        self._course: tuple[float, float] | None = None  # the target's last course (unit N, E)

    def setup(self, target_system: int) -> list[Any]:
        """The PARAM_SETs of the follow offset (the target is the set-point, or for ArduPilot
        ``ARDUPILOT_ABOVE_M`` under it)."""
        self.target_system = target_system
        c, mav, sysid = self.cfg, self.mav, self.mav.srcSystem
        comp = c.target_component
        if c.flavor == "ardupilot":
            values = {"FOLL_ENABLE": 1.0, "FOLL_SYSID": float(sysid), "FOLL_OFS_TYPE": 0.0,
                      "FOLL_OFS_X": 0.0, "FOLL_OFS_Y": 0.0, "FOLL_OFS_Z": -ARDUPILOT_ABOVE_M,
                      "FOLL_ALT_TYPE": 0.0}  # fmt: skip
        else:
            values = {
                "FLW_TGT_DST": self.px4_distance_m,
                "FLW_TGT_FA": 180.0,
                "FLW_TGT_RS": PX4_RESPONSIVENESS,
            }
        return [_param(mav, target_system, comp, n, v) for n, v in values.items()]

    def messages(self, sp: SetPoint) -> list[Any]:
        """FOLLOW_TARGET for ``sp`` (plus the beacon, plus PX4's height when it changed)."""
        out: list[Any] = []
        if self.cfg.flavor == "px4":
            out.extend(self._px4_height(sp))
            sp = self._px4_shifted(sp)
        else:
            sp = replace(sp, alt_m=sp.alt_m - ARDUPILOT_ABOVE_M)
        stamp_ms = self._stamp_ms(sp.time_s)
        out.append(self.follow_target(sp, stamp_ms))
        if self.cfg.beacon:
            out.append(self.beacon(sp, stamp_ms))
        return out

    def follow_target(self, sp: SetPoint, stamp_ms: int) -> Any:
        vel = [sp.v_north_m_s, sp.v_east_m_s, sp.v_down_m_s]
        yaw = math.radians(sp.yaw_deg) / 2.0
        q = [math.cos(yaw), 0.0, 0.0, math.sin(yaw)]  # heading only: rotation about down
        return self.mav.follow_target_encode(
            stamp_ms, FOLLOW_CAPS, round(sp.lat_deg * 1e7), round(sp.lon_deg * 1e7),
            float(sp.alt_m), vel, [0.0, 0.0, 0.0], q, [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0], 0,
        )  # fmt: skip

    def beacon(self, sp: SetPoint, stamp_ms: int) -> Any:
        hdg = round((sp.yaw_deg % 360.0) * 100) % 36000
        return self.mav.global_position_int_encode(
            stamp_ms & 0xFFFFFFFF, round(sp.lat_deg * 1e7), round(sp.lon_deg * 1e7),
            round(sp.alt_m * 1000), round((sp.alt_m - self.cfg.home_alt_m) * 1000),
            _cm_s(sp.v_north_m_s), _cm_s(sp.v_east_m_s), _cm_s(sp.v_down_m_s), hdg,
        )  # fmt: skip

    def _stamp_ms(self, time_s: float) -> int:
        return max(0, round((time_s - self.boot_time_s) * 1000))

    def _px4_height(self, sp: SetPoint) -> list[Any]:
        height = sp.alt_m - self.cfg.home_alt_m
        last = self._height_sent_m
        if last is not None and abs(height - last) < HEIGHT_RESEND_M:
            return []
        self._height_sent_m = height
        return [_param(self.mav, self.target_system, self.cfg.target_component,
                       "FLW_TGT_HT", height)]  # fmt: skip

    @property
    def px4_distance_m(self) -> float:
        return max(self.cfg.px4_distance_m, PX4_MIN_DISTANCE_M)

    def _px4_shifted(self, sp: SetPoint) -> SetPoint:
        dist = self.px4_distance_m
        speed = math.hypot(sp.v_north_m_s, sp.v_east_m_s)
        if speed >= PX4_MOVING_M_S:
            self._course = (sp.v_north_m_s / speed, sp.v_east_m_s / speed)
        if self._course is None:
            return sp
        lat, lon = flat_earth_point(
            sp.lat_deg, sp.lon_deg, dist * self._course[0], dist * self._course[1]
        )
        return SetPoint(sp.time_s, lat, lon, sp.alt_m, sp.v_north_m_s, sp.v_east_m_s,
                        sp.v_down_m_s, sp.yaw_deg)  # fmt: skip


def _cm_s(v_m_s: float) -> int:
    return max(-32768, min(32767, round(v_m_s * 100)))
