"""The flight modes' behaviours over the autopilot: what the loops are asked to fly, and when.

One ``Flight`` owns the dynamics, the autopilot, the rotor control and the current behaviour
(modes.py): position hold, external set-points (GUIDED / OFFBOARD), take-off, land, return to
launch and follow. The local frame is north/east/up from home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim_vehicle.heli import follow, modes
from sim_vehicle.heli.autopilot import (
    XY_ATT,
    XY_POS,
    XY_VEL,
    YAW_ANGLE,
    YAW_RATE,
    Z_POS,
    Z_VEL,
    Autopilot,
    Target,
)
from sim_vehicle.heli.dynamics import HeliDynamics
from sim_vehicle.heli.params import Params
from sim_vehicle.heli.rotor import RotorControl
from sim_vehicle.heli.setpoints import Setpoint

LAND_ALT_LOW_M = 10.0  # below this LAND descends at LAND_SPEED (ArduCopter's LAND_ALT_LOW)


@dataclass(frozen=True, slots=True)
class Lead:
    """A followed target in the local frame, with the time it refers to."""

    time_s: float
    north_m: float
    east_m: float
    up_m: float
    v_north_m_s: float
    v_east_m_s: float
    v_up_m_s: float
    heading_deg: float | None = None  # the lead's own heading, when it says (GLOBAL_POSITION_INT)


class Flight:
    """Behaviour, arming state and rotor of the simulated helicopter; stepped at a fixed rate."""

    def __init__(self, params: Params, dyn: HeliDynamics, flavor: str) -> None:
        self.params, self.dyn, self.flavor = params, dyn, flavor
        self.ap = Autopilot(params)
        self.rotor = RotorControl()
        self.target = Target()
        self.behaviour = modes.STABILIZE if flavor == "ardupilot" else modes.HOLD
        self.armed = False
        self.armed_at = 0.0
        self.interlock = False
        self.takeoff_up_m: float | None = None
        self.setpoint: Setpoint | None = None
        self.lead: Lead | None = None
        self.rtl_phase = ""
        self.landed_since: float | None = 0.0
        self.events: list[str] = []  # STATUSTEXTs for the vehicle to send
        self.requests: list[str] = []  # behaviours the flight switches to by itself
        self.disarm_reason: str | None = None
        self._hold = (0.0, 0.0, 0.0, 0.0)
        self._offsets_were_zero = False  # FOLLOW set FOLL_OFS_* from the separation

    # --- commands ----------------------------------------------------------------------------

    def enter(self, behaviour: str) -> None:
        """Start a behaviour from the current state."""
        d = self.dyn
        if self._offsets_were_zero and behaviour != modes.FOLLOW:
            follow.clear_offsets(self.params)  # as AP_Follow::clear_offsets_if_required
            self._offsets_were_zero = False
        self.behaviour = behaviour
        self._hold = (d.n, d.e, d.u, d.yaw)
        if self.flavor == "px4" and behaviour == modes.HOLD and not d.on_ground:
            self._hold = (*self._stop_point(), d.u, d.yaw)
        if behaviour == modes.RTL:
            self.rtl_phase = "climb"
        if behaviour not in (modes.GUIDED, modes.TAKEOFF):
            self.takeoff_up_m = None
        if behaviour in (modes.GUIDED, modes.OFFBOARD):
            self.setpoint = None

    def _stop_point(self) -> tuple[float, float]:
        """Where PX4's Hold (AUTO.LOITER) puts a moving multicopter: the point its braking ends,
        ahead along its course (Navigator::preproject_stop_point, computeBrakingDistanceFrom-
        Velocity: v * (v / (2 MPC_ACC_HOR) + 0.6 s), 0.6 being 0.6 MPC_JERK_AUTO / MPC_JERK_AUTO),
        not where Hold began: 8 m on from 5.5 m/s."""
        d = self.dyn
        v = math.hypot(d.vn, d.ve)
        if v < 1e-3:
            return d.n, d.e
        ahead_m = v * (v / (2.0 * self.params["MPC_ACC_HOR"]) + 0.6)
        return d.n + ahead_m * d.vn / v, d.e + ahead_m * d.ve / v

    def arm(self, now: float) -> None:
        self.armed, self.armed_at = True, now
        self.disarm_reason = None
        self._hold = (self.dyn.n, self.dyn.e, self.dyn.u, self.dyn.yaw)

    def disarm(self, reason: str) -> None:
        self.armed = False
        self.takeoff_up_m = None
        self.disarm_reason = reason
        self.events.append(f"Disarming motors: {reason}")

    def takeoff(self, up_m: float) -> None:
        self.takeoff_up_m = up_m
        self._hold = (self.dyn.n, self.dyn.e, up_m, self.dyn.yaw)

    @property
    def landed(self) -> bool:
        return self.dyn.on_ground

    # --- stepping ----------------------------------------------------------------------------

    def step(self, now: float, dt: float) -> None:
        d = self.dyn
        p = self.params
        spin = self.armed and (self.interlock or self.flavor == "px4")
        runup = p["H_RSC_RUNUP_TIME"] if self.flavor == "ardupilot" else p["COM_SPOOLUP_TIME"]
        event = self.rotor.step(spin, runup, dt)
        if event:
            self.events.append(event)
        d.rotor_cmd = self.rotor.setpoint
        if not self.armed:
            self._idle()
        else:
            self._fly(now, dt)
        d.step(dt)
        self._after(now)

    def _idle(self) -> None:
        d = self.dyn
        d.collective = d.cyclic_lon = d.cyclic_lat = d.pedal = 0.0
        self.ap.reset()

    def _fly(self, now: float, dt: float) -> None:
        t = self.target
        self._aim(now, t)
        d = self.dyn
        climbing = (t.z == Z_POS and t.up_m > 0.3) or (t.z == Z_VEL and t.v_up_m_s > 0.0)
        if d.on_ground and not (climbing and self.rotor.runup_complete and self._may_lift()):
            self._idle()
            return
        self.ap.step(d, t, dt)

    def _may_lift(self) -> bool:
        if self.behaviour in (modes.LAND,):
            return False
        if self.flavor == "ardupilot" and self.behaviour == modes.GUIDED:
            return self.takeoff_up_m is not None  # GUIDED lifts off only with a take-off
        return self.behaviour != modes.STABILIZE

    def _after(self, now: float) -> None:
        d = self.dyn
        if d.on_ground:
            if self.landed_since is None:
                self.landed_since = now
        else:
            self.landed_since = None
        if self.takeoff_up_m is not None and d.u >= self.takeoff_up_m - 0.1:
            up, self.takeoff_up_m = self.takeoff_up_m, None
            self.events.append("Takeoff complete")
            if self.behaviour == modes.TAKEOFF:
                self.requests.append(modes.HOLD)
            self._hold = (self._hold[0], self._hold[1], up, self._hold[3])

    # --- targets per behaviour ---------------------------------------------------------------

    def _aim(self, now: float, t: Target) -> None:
        b = self.behaviour
        if b == modes.STABILIZE:
            t.xy, t.roll_rad, t.pitch_rad = XY_ATT, 0.0, 0.0
            t.z, t.v_up_m_s = Z_VEL, 0.0
            self._yaw_hold(t)
        elif b in (modes.GUIDED, modes.OFFBOARD):
            self._aim_setpoint(now, t)
        elif b == modes.LAND:
            self._aim_land(t)
        elif b == modes.RTL:
            self._aim_rtl(t)
        elif b == modes.FOLLOW:
            self._aim_follow(now, t)
        else:  # HOLD, TAKEOFF
            self._aim_hold(t)

    def _aim_hold(self, t: Target) -> None:
        n, e, u, _ = self._hold
        up = self.takeoff_up_m if self.takeoff_up_m is not None else u
        self._pos(t, n, e, up)
        self._yaw_hold(t)

    def _pos(self, t: Target, n: float, e: float, up: float) -> None:
        t.xy, t.north_m, t.east_m = XY_POS, n, e
        t.v_north_m_s = t.v_east_m_s = t.a_north_m_s2 = t.a_east_m_s2 = 0.0
        t.z, t.up_m, t.v_up_m_s = Z_POS, up, 0.0

    def _yaw_hold(self, t: Target) -> None:
        t.yaw_mode, t.yaw_rad, t.yaw_rate_rad_s = YAW_ANGLE, self._hold[3], 0.0

    def _aim_setpoint(self, now: float, t: Target) -> None:
        sp = self.setpoint
        if sp is None or self.takeoff_up_m is not None:
            self._aim_hold(t)
            return
        if self.flavor == "ardupilot" and now - sp.time_s > self.params["GUID_TIMEOUT"]:
            sp = self._guided_timeout(sp)
            if sp.pos_neu_m is None:
                self._aim_hold(t)
                return
        vel = sp.vel_neu_m_s or (0.0, 0.0, 0.0)
        acc = sp.acc_neu_m_s2 or (0.0, 0.0, 0.0)
        if sp.pos_neu_m is not None:
            self._pos(t, *sp.pos_neu_m)
            t.v_up_m_s = vel[2]
        else:
            t.xy, t.z, t.v_up_m_s = XY_VEL, Z_VEL, vel[2]
        t.v_north_m_s, t.v_east_m_s = vel[0], vel[1]
        t.a_north_m_s2, t.a_east_m_s2 = acc[0], acc[1]
        if sp.yaw_rad is not None:
            t.yaw_mode, t.yaw_rad = YAW_ANGLE, sp.yaw_rad
            t.yaw_rate_rad_s = sp.yaw_rate_rad_s or 0.0
        elif sp.yaw_rate_rad_s is not None:
            t.yaw_mode, t.yaw_rate_rad_s = YAW_RATE, sp.yaw_rate_rad_s
        else:
            self._yaw_hold(t)

    def _guided_timeout(self, sp: Setpoint) -> Setpoint:
        """ArduPilot: velocity and acceleration stop after GUID_TIMEOUT; positions persist."""
        d = self.dyn
        if sp.pos_neu_m is None:
            self._hold = (d.n, d.e, d.u, d.yaw)
            self.setpoint = None
        rate = None if sp.yaw_rate_rad_s is None else 0.0
        return Setpoint(sp.time_s, sp.pos_neu_m, None, None, sp.yaw_rad, rate)

    def _aim_land(self, t: Target) -> None:
        n, e, _, _ = self._hold
        self._pos(t, n, e, 0.0)
        fast = self.params["PILOT_SPEED_DN"] / 100.0
        slow = self.params["LAND_SPEED"] / 100.0
        t.z, t.v_up_m_s = Z_VEL, -(fast if self.dyn.u > LAND_ALT_LOW_M else slow)
        self._yaw_hold(t)

    def _aim_rtl(self, t: Target) -> None:
        d = self.dyn
        p = self.params
        rtl_up = p["RTL_ALT"] / 100.0 if self.flavor == "ardupilot" else p["RTL_RETURN_ALT"]
        if self.rtl_phase == "climb":
            n, e, u, _ = self._hold
            up = max(u, rtl_up)
            self._pos(t, n, e, up)
            if d.u >= up - 0.3:
                self.rtl_phase = "return"
                self._hold = (0.0, 0.0, up, d.yaw)
        elif self.rtl_phase == "return":
            self._pos(t, 0.0, 0.0, self._hold[2])
            if math.hypot(d.n, d.e) < 0.5 and math.hypot(d.vn, d.ve) < 0.3:
                self.rtl_phase = "land"
                self._hold = (0.0, 0.0, d.u, d.yaw)
        else:
            self._aim_land(t)
            return
        self._yaw_hold(t)

    def _aim_follow(self, now: float, t: Target) -> None:
        lead = self.lead
        aim = None
        if lead is not None and now - lead.time_s <= self.params_follow_timeout():
            aim = self.follow_point(now, lead)
        if aim is None:
            self._aim_hold(t)
            return
        n, e, up, yaw = aim
        self._pos(t, n, e, up)
        assert lead is not None
        t.v_north_m_s, t.v_east_m_s = lead.v_north_m_s, lead.v_east_m_s
        t.yaw_mode, t.yaw_rad, t.yaw_rate_rad_s = YAW_ANGLE, yaw, 0.0
        self._hold = (self.dyn.n, self.dyn.e, self.dyn.u, yaw)

    def params_follow_timeout(self) -> float:
        return self.params["FOLL_TIMEOUT"] if self.flavor == "ardupilot" else 3.0

    def follow_point(self, now: float, lead: Lead) -> tuple[float, float, float, float] | None:
        """Where the follow mode puts the helicopter: (north, east, up, yaw) of the set-point;
        None when ArduPilot has no target (too far, or relative offsets without a heading), or
        PX4's FLW_TGT_DST is 0."""
        p = self.params
        dt = now - lead.time_s
        n = lead.north_m + lead.v_north_m_s * dt
        e = lead.east_m + lead.v_east_m_s * dt
        moving = math.hypot(lead.v_north_m_s, lead.v_east_m_s) > 0.3
        course = math.atan2(lead.v_east_m_s, lead.v_north_m_s) if moving else self.dyn.yaw
        if self.flavor == "ardupilot":
            return self._ardupilot_point(n, e, lead.up_m + lead.v_up_m_s * dt, lead, course)
        ang = course + math.radians(p["FLW_TGT_FA"])
        dist = p["FLW_TGT_DST"]
        if dist <= 0.0:  # PX4 divides its orbit limits by it: NaN, no target flown (measured)
            return None
        return n + dist * math.cos(ang), e + dist * math.sin(ang), p["FLW_TGT_HT"], course

    def _ardupilot_point(
        self, n: float, e: float, up: float, lead: Lead, course: float
    ) -> tuple[float, float, float, float] | None:
        """AP_Follow's target: the lead plus its offsets (``sim_vehicle.heli.follow``)."""
        d, p = self.dyn, self.params
        apart = (d.n - n, d.e - e, up - d.u)  # the helicopter from the lead, NED
        if p["FOLL_DIST_MAX"] > 0 and math.dist(apart, (0.0, 0.0, 0.0)) > p["FOLL_DIST_MAX"]:
            return None
        if follow.init_offsets(p, apart, lead.heading_deg):
            self._offsets_were_zero = True
        offsets = follow.offsets_ned(p, lead.heading_deg)
        if offsets is None:
            return None
        on, oe, od = offsets
        return n + on, e + oe, up - od, course
