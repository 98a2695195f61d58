"""Flight dynamics of a single-main-rotor helicopter with a tail rotor, near hover.

A reduced rigid-body model, integrated in plain floats (semi-implicit Euler) at a fixed step:

- translation in a local north/east/up frame: thrust along the rotor disc's normal (the body's
  attitude plus the disc's tilt), gravity, linear plus quadratic drag against the air (which
  moves with the wind and its gusts);
- rotation: Euler angles driven by body rates p, q, r; pitch and roll accelerate in proportion
  to the disc's tilt relative to the body (hub stiffness and thrust offset), the disc follows
  the cyclic with a first-order flapping lag and lags the body's own rate (tau * q, the rotor's
  natural damping) and flaps back with airspeed; yaw from the tail-rotor pedal against the
  main rotor's torque, which grows with collective (the coupling a real tail needs trimmed);
- thrust from collective times the square of rotor speed, which follows the governor's
  set-point with a lag, so a rotor that is still running up cannot lift the helicopter;
- heave damping (thrust falls with climb rate) and mass that grows with a carried bucket.

Left out on purpose: blade-element aerodynamics, ground effect, retreating-blade effects and
translational lift (slow flight only), the tail rotor's side force, the bucket's swing on its
line. Ground contact: flat ground at height 0; on it the helicopter sits level and still until
thrust exceeds its weight; a touchdown is detected and its vertical speed kept.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from sim_vehicle.heli.airframe import G_M_S2, Airframe


@dataclass(frozen=True, slots=True)
class HeliState:
    """A snapshot of the helicopter's true state (local frame at home: north, east, up)."""

    time_s: float
    north_m: float
    east_m: float
    up_m: float
    v_north_m_s: float
    v_east_m_s: float
    v_up_m_s: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    rotor_speed: float
    on_ground: bool


class Wind:
    """Mean wind plus first-order Gauss-Markov gusts on each axis, from a seeded generator."""

    def __init__(
        self,
        speed_m_s: float = 0.0,
        from_deg: float = 0.0,
        gust_m_s: float = 0.0,
        tau_s: float = 2.0,
        seed: int = 0,
    ) -> None:
        to = math.radians(from_deg) + math.pi
        self.mean_n = speed_m_s * math.cos(to)
        self.mean_e = speed_m_s * math.sin(to)
        self.gust_m_s = gust_m_s
        self.tau_s = tau_s
        self.gn = self.ge = self.gu = 0.0
        self._rng = random.Random(seed)

    def step(self, dt: float) -> None:
        if self.gust_m_s <= 0.0:
            return
        a = dt / self.tau_s
        s = self.gust_m_s * math.sqrt(2.0 * a)
        g = self._rng.gauss
        self.gn += -a * self.gn + s * g(0.0, 1.0)
        self.ge += -a * self.ge + s * g(0.0, 1.0)
        self.gu += -a * self.gu + 0.3 * s * g(0.0, 1.0)

    def velocity(self) -> tuple[float, float, float]:
        """Air velocity (north, east, up) m/s at the helicopter now."""
        return self.mean_n + self.gn, self.mean_e + self.ge, self.gu


class HeliDynamics:
    """The helicopter's state and its integration. Inputs are plain attributes, set per step:

    ``collective`` 0..1 (thrust fraction), ``cyclic_lon`` / ``cyclic_lat`` -1..1 (positive
    pitches the nose up / rolls right), ``pedal`` -1..1 (positive yaws right), ``rotor_cmd``
    0..1 (the governor's rotor-speed set-point).
    """

    def __init__(self, airframe: Airframe | None = None, wind: Wind | None = None) -> None:
        self.af = airframe or Airframe()
        self.wind = wind or Wind()
        self.payload_kg = 0.0
        self.time_s = 0.0
        self.n = self.e = self.u = 0.0
        self.vn = self.ve = self.vu = 0.0
        self.roll = self.pitch = self.yaw = 0.0
        self.p = self.q = self.r = 0.0
        self.tilt_lon = self.tilt_lat = 0.0  # disc tilt relative to the body, rad
        self.rotor = 0.0  # rotor speed, fraction of nominal
        self.on_ground = True
        self.touchdowns = 0
        self.last_touchdown_m_s = 0.0
        self.collective = 0.0
        self.cyclic_lon = self.cyclic_lat = 0.0
        self.pedal = 0.0
        self.rotor_cmd = 0.0

    @property
    def mass_kg(self) -> float:
        return self.af.mass_kg + self.payload_kg

    def thrust_n(self) -> float:
        """Main-rotor thrust now, N."""
        af = self.af
        w2 = self.rotor * self.rotor
        t = af.thrust_max_ratio * af.mass_kg * G_M_S2 * self.collective
        t -= af.mass_kg * af.heave_damping_1_s * (self.vu - self.wind.gu)
        return max(0.0, t * w2)

    def step(self, dt: float) -> None:
        """Advance the state by ``dt`` seconds."""
        af = self.af
        self.time_s += dt
        self.wind.step(dt)
        self.rotor += (self.rotor_cmd - self.rotor) * min(1.0, dt / af.rotor_tau_s)
        self._rotate(dt)
        self._translate(dt)

    def _rotate(self, dt: float) -> None:
        af = self.af
        wn, we, _wu = self.wind.velocity()
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        u_air = (self.vn - wn) * cy + (self.ve - we) * sy
        v_air = -(self.vn - wn) * sy + (self.ve - we) * cy
        tau = af.flap_tau_s
        k = min(1.0, dt / tau)
        cmax = af.cyclic_max_rad
        fb = af.flap_back_rad_per_m_s
        lon = max(-1.0, min(1.0, self.cyclic_lon)) * cmax + fb * u_air - tau * self.q
        lat = max(-1.0, min(1.0, self.cyclic_lat)) * cmax - fb * v_air - tau * self.p
        self.tilt_lon += (lon - self.tilt_lon) * k
        self.tilt_lat += (lat - self.tilt_lat) * k
        if self.on_ground:
            self.p = self.q = self.r = 0.0
            return
        w2 = self.rotor * self.rotor
        ped = max(-1.0, min(1.0, self.pedal))
        self.q += (af.pitch_moment_1_s2 * w2 * self.tilt_lon) * dt
        self.p += (af.roll_moment_1_s2 * w2 * self.tilt_lat) * dt
        yaw_acc = w2 * (af.yaw_pedal_1_s2 * ped - af.yaw_torque_1_s2 * self.collective)
        self.r += (yaw_acc - af.yaw_damping_1_s * self.r) * dt
        sr, cr = math.sin(self.roll), math.cos(self.roll)
        cp = math.cos(self.pitch)
        tp = math.tan(self.pitch)
        qs_rc = self.q * sr + self.r * cr
        self.roll += (self.p + qs_rc * tp) * dt
        self.pitch += (self.q * cr - self.r * sr) * dt
        self.yaw = (self.yaw + qs_rc / cp * dt + math.pi) % (2.0 * math.pi) - math.pi

    def _translate(self, dt: float) -> None:
        af = self.af
        m = self.mass_kg
        t = self.thrust_n()
        # thrust along the disc normal: body -z tilted by the disc (small disc angles)
        fx, fy, fz = -t * self.tilt_lon, t * self.tilt_lat, -t
        sr, cr = math.sin(self.roll), math.cos(self.roll)
        sp, cp = math.sin(self.pitch), math.cos(self.pitch)
        sy, cy = math.sin(self.yaw), math.cos(self.yaw)
        f_n = cp * cy * fx + (sr * sp * cy - cr * sy) * fy + (cr * sp * cy + sr * sy) * fz
        f_e = cp * sy * fx + (sr * sp * sy + cr * cy) * fy + (cr * sp * sy - sr * cy) * fz
        f_up = -(-sp * fx + sr * cp * fy + cr * cp * fz)
        wn, we, wu = self.wind.velocity()
        an, ae, au = self.vn - wn, self.ve - we, self.vu - wu
        speed = math.sqrt(an * an + ae * ae + au * au)
        drag = af.drag_lin_1_s + af.drag_quad_1_m * speed
        acc_n = f_n / m - drag * an
        acc_e = f_e / m - drag * ae
        acc_u = f_up / m - G_M_S2 - drag * au
        if self.on_ground:
            if acc_u <= 0.0:
                self.vn = self.ve = self.vu = 0.0
                return
            self.on_ground = False
        self.vn += acc_n * dt
        self.ve += acc_e * dt
        self.vu += acc_u * dt
        self.n += self.vn * dt
        self.e += self.ve * dt
        self.u += self.vu * dt
        if self.u <= 0.0:
            self._touch_down()

    def _touch_down(self) -> None:
        self.last_touchdown_m_s = -self.vu
        self.touchdowns += 1
        self.u = 0.0
        self.vn = self.ve = self.vu = 0.0
        self.p = self.q = self.r = 0.0
        self.roll = self.pitch = 0.0
        self.on_ground = True

    def state(self) -> HeliState:
        return HeliState(
            self.time_s,
            self.n,
            self.e,
            self.u,
            self.vn,
            self.ve,
            self.vu,
            self.roll,
            self.pitch,
            self.yaw,
            self.p,
            self.q,
            self.r,
            self.rotor,
            self.on_ground,
        )
