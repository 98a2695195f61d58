"""The original design's flight control: cascaded PID loops per channel.

Longitudinal and lateral: position (P, with the target's velocity as feed-forward) -> velocity
(PID, with the target's acceleration as feed-forward) -> attitude (P) -> angular rate (PID, the
stability augmentation) -> cyclic. Heading: heading error (P) -> yaw rate (PI, the heading-hold
gyro) -> pedal, with collective-to-yaw feed-forward for the main rotor's torque (H_COL2YAW).
Height: height error (P, limited to the climb and descent speeds) -> climb rate (PI) ->
collective, around the hover collective (H_COL_HOVER) and tilted by 1/cos of the attitude.
So height is a position loop over a climb-rate loop, not a PID on height directly: the climb
rate limit then shapes every take-off and landing, and the take-off cannot overshoot by more
than the climb-rate loop's own lag.

Gains come from the parameter table (params.py); ``load`` re-reads them after a PARAM_SET.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim_vehicle.heli.airframe import G_M_S2
from sim_vehicle.heli.dynamics import HeliDynamics
from sim_vehicle.heli.params import Params
from sim_vehicle.heli.pid import Pid

XY_POS, XY_VEL, XY_ATT = "pos", "vel", "att"
Z_POS, Z_VEL = "pos", "vel"
YAW_ANGLE, YAW_RATE = "angle", "rate"


@dataclass(slots=True)
class Target:
    """What the flight mode asks of the loops (local frame: north, east, up; yaw in rad).

    ``xy`` is ``pos`` (position with velocity and acceleration feed-forward), ``vel``
    (velocity with acceleration feed-forward) or ``att`` (level attitude: roll_rad/pitch_rad).
    """

    xy: str = XY_POS
    north_m: float = 0.0
    east_m: float = 0.0
    v_north_m_s: float = 0.0
    v_east_m_s: float = 0.0
    a_north_m_s2: float = 0.0
    a_east_m_s2: float = 0.0
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    z: str = Z_POS
    up_m: float = 0.0
    v_up_m_s: float = 0.0
    yaw_mode: str = YAW_ANGLE
    yaw_rad: float = 0.0
    yaw_rate_rad_s: float = 0.0


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Autopilot:
    """Steps the cascade once per physics step and writes the dynamics' inputs."""

    def __init__(self, params: Params) -> None:
        self.params = params
        self.load()
        # last commands, kept for telemetry and tests
        self.cmd_v_north = self.cmd_v_east = self.cmd_v_up = 0.0
        self.cmd_roll = self.cmd_pitch = 0.0
        self.cmd_p = self.cmd_q = self.cmd_r = 0.0

    def load(self) -> None:
        """(Re)read the gains from the parameter table."""
        p = self.params
        self.rate_roll = Pid(p["ATC_RAT_RLL_P"], p["ATC_RAT_RLL_I"], p["ATC_RAT_RLL_D"], 0.3)
        self.rate_pitch = Pid(p["ATC_RAT_PIT_P"], p["ATC_RAT_PIT_I"], p["ATC_RAT_PIT_D"], 0.3)
        self.rate_yaw = Pid(p["ATC_RAT_YAW_P"], p["ATC_RAT_YAW_I"], p["ATC_RAT_YAW_D"], 0.5)
        self.vel_n = Pid(p["PSC_VELXY_P"], p["PSC_VELXY_I"], p["PSC_VELXY_D"], 3.0)
        self.vel_e = Pid(p["PSC_VELXY_P"], p["PSC_VELXY_I"], p["PSC_VELXY_D"], 3.0)
        self.vel_z = Pid(p["PSC_VELZ_P"], p["PSC_VELZ_I"], p["PSC_VELZ_D"], 0.3)
        self.ang_roll_p = p["ATC_ANG_RLL_P"]
        self.ang_pitch_p = p["ATC_ANG_PIT_P"]
        self.ang_yaw_p = p["ATC_ANG_YAW_P"]
        self.yaw_rate_max = math.radians(p["ATC_RATE_Y_MAX"])
        self.angle_max = math.radians(p["ANGLE_MAX"] / 100.0)
        self.vel_ff = p["PSC_VELXY_FF"]
        self.pos_xy_p = p["PSC_POSXY_P"]
        self.pos_z_p = p["PSC_POSZ_P"]
        self.speed_max = p["WPNAV_SPEED"] / 100.0
        self.climb_max = p["PILOT_SPEED_UP"] / 100.0
        self.descent_max = p["PILOT_SPEED_DN"] / 100.0
        self.col_hover = p["H_COL_HOVER"]
        self.col2yaw = p["H_COL2YAW"]

    def reset(self) -> None:
        """Forget the integrators (on the ground, as ArduPilot does while landed)."""
        for pid in (self.rate_roll, self.rate_pitch, self.rate_yaw, self.vel_n, self.vel_e):
            pid.reset()
        self.vel_z.reset()

    def step(self, heli: HeliDynamics, t: Target, dt: float) -> None:
        """Run every loop once and set the helicopter's collective, cyclic and pedal."""
        integrate = not heli.on_ground
        roll_d, pitch_d = self._horizontal(heli, t, dt, integrate)
        self._attitude(heli, roll_d, pitch_d, dt, integrate)
        self._heading(heli, t, dt, integrate)
        self._height(heli, t, dt, integrate)

    def _horizontal(
        self, h: HeliDynamics, t: Target, dt: float, integrate: bool
    ) -> tuple[float, float]:
        if t.xy == XY_ATT:
            self.vel_n.reset()
            self.vel_e.reset()
            return t.roll_rad, t.pitch_rad
        vn, ve = t.v_north_m_s * self.vel_ff, t.v_east_m_s * self.vel_ff
        if t.xy == XY_POS:
            kp = self.pos_xy_p
            cn, ce = kp * (t.north_m - h.n), kp * (t.east_m - h.e)
            c = math.hypot(cn, ce)
            if c > self.speed_max:
                cn, ce = cn * self.speed_max / c, ce * self.speed_max / c
            vn, ve = vn + cn, ve + ce
        self.cmd_v_north, self.cmd_v_east = vn, ve
        an = self.vel_n.step(vn - h.vn, h.vn, dt, integrate) + t.a_north_m_s2
        ae = self.vel_e.step(ve - h.ve, h.ve, dt, integrate) + t.a_east_m_s2
        cy, sy = math.cos(h.yaw), math.sin(h.yaw)
        a_fwd, a_right = an * cy + ae * sy, -an * sy + ae * cy
        lim = self.angle_max
        pitch = -math.atan(a_fwd / G_M_S2)
        roll = math.atan(a_right * math.cos(pitch) / G_M_S2)
        return max(-lim, min(lim, roll)), max(-lim, min(lim, pitch))

    def _attitude(
        self, h: HeliDynamics, roll_d: float, pitch_d: float, dt: float, integrate: bool
    ) -> None:
        self.cmd_roll, self.cmd_pitch = roll_d, pitch_d
        p_d = self.ang_roll_p * (roll_d - h.roll)
        q_d = self.ang_pitch_p * (pitch_d - h.pitch)
        self.step_rates(h, p_d, q_d, dt, integrate)

    def step_rates(
        self, h: HeliDynamics, p_d: float, q_d: float, dt: float, integrate: bool = True
    ) -> None:
        """The stability augmentation alone: body roll and pitch rates to cyclic."""
        self.cmd_p, self.cmd_q = p_d, q_d
        h.cyclic_lat = self.rate_roll.step(p_d - h.p, h.p, dt, integrate)
        h.cyclic_lon = self.rate_pitch.step(q_d - h.q, h.q, dt, integrate)

    def _heading(self, h: HeliDynamics, t: Target, dt: float, integrate: bool) -> None:
        if t.yaw_mode == YAW_ANGLE:
            r_d = self.ang_yaw_p * wrap_pi(t.yaw_rad - h.yaw) + t.yaw_rate_rad_s
        else:
            r_d = t.yaw_rate_rad_s
        lim = self.yaw_rate_max
        r_d = max(-lim, min(lim, r_d))
        self.cmd_r = r_d
        h.pedal = self.rate_yaw.step(r_d - h.r, h.r, dt, integrate) + self.col2yaw * h.collective

    def _height(self, h: HeliDynamics, t: Target, dt: float, integrate: bool) -> None:
        climb = t.v_up_m_s
        if t.z == Z_POS:
            climb += self.pos_z_p * (t.up_m - h.u)
        climb = max(-self.descent_max, min(self.climb_max, climb))
        self.cmd_v_up = climb
        tilt = max(0.5, math.cos(h.roll) * math.cos(h.pitch))
        col = self.col_hover / tilt + self.vel_z.step(climb - h.vu, h.vu, dt, integrate)
        h.collective = max(0.0, min(1.0, col))
