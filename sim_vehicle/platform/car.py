"""The car: a kinematic bicycle with rear drive and front steering, and its control loops.

The state is the rear axle's position (no lateral slip there in a kinematic model), the true
heading, the forward speed and the front wheels' steering angle. The steering servo turns at a
limited rate up to a limited angle; the drive accelerates and brakes within limits against a
rolling resistance. The car's centre (the body frame's origin) is half a wheelbase ahead of
the rear axle.

The control loops are the original design's: a speed loop (PI) and a heading loop, a PID on
heading in which the derivative term is the measured yaw rate (yaw-rate feedback), fed by a
line-of-sight path-following law: aim at a point ``lookahead`` ahead along the path, so the
heading command is the path's heading minus atan(cross_track / lookahead). Curvature feeds
forward into both the steering angle and the yaw-rate reference, so arcs are held too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim_vehicle.platform.path import wrap_pi


@dataclass(frozen=True, slots=True)
class CarParams:
    """The car's limits and its control gains (angles in degrees, gains per radian)."""

    max_steer_deg: float = 30.0
    steer_rate_deg_s: float = 60.0
    max_accel_m_s2: float = 0.8
    max_brake_m_s2: float = 2.0
    rolling_resistance_m_s2: float = 0.15
    speed_kp: float = 1.2
    speed_ki: float = 0.4
    heading_kp: float = 2.0
    heading_ki: float = 0.02
    #: The heading integrator runs only within this error, so a turn does not wind it up.
    heading_int_band_deg: float = 3.0
    yaw_rate_kd: float = 0.25
    lookahead_min_m: float = 2.0
    lookahead_time_s: float = 1.5

    def min_turn_radius_m(self, wheelbase_m: float) -> float:
        return wheelbase_m / math.tan(math.radians(self.max_steer_deg))


class Car:
    """The true state of the car, stepped at a fixed rate."""

    __slots__ = (
        "_max_steer",
        "_steer_rate",
        "_tan_steer",
        "accel_cmd_m_s2",
        "east_m",
        "heading_rad",
        "north_m",
        "params",
        "speed_m_s",
        "steer_cmd_rad",
        "steer_rad",
        "wheelbase_m",
        "yaw_rate_rad_s",
    )

    def __init__(
        self,
        params: CarParams,
        wheelbase_m: float,
        north_m: float,
        east_m: float,
        heading_rad: float,
    ) -> None:
        """Place the car with its centre at (north_m, east_m), standing still."""
        self.params = params
        self.wheelbase_m = wheelbase_m
        half = wheelbase_m / 2.0
        self.north_m = north_m - half * math.cos(heading_rad)
        self.east_m = east_m - half * math.sin(heading_rad)
        self.heading_rad = heading_rad
        self.speed_m_s = 0.0
        self.steer_rad = 0.0
        self.steer_cmd_rad = 0.0
        self.accel_cmd_m_s2 = 0.0
        self.yaw_rate_rad_s = 0.0
        self._max_steer = math.radians(params.max_steer_deg)
        self._steer_rate = math.radians(params.steer_rate_deg_s)
        self._tan_steer = 0.0

    def step(self, dt_s: float) -> None:
        """Advance the kinematics by ``dt_s`` (explicit Euler at the physics rate)."""
        p = self.params
        lim = self._max_steer
        cmd = self.steer_cmd_rad
        cmd = lim if cmd > lim else (-lim if cmd < -lim else cmd)
        steer = self.steer_rad
        d = cmd - steer
        if d:
            max_d = self._steer_rate * dt_s
            steer += max_d if d > max_d else (-max_d if d < -max_d else d)
            self.steer_rad = steer
            self._tan_steer = math.tan(steer)
        a = self.accel_cmd_m_s2
        if a > p.max_accel_m_s2:
            a = p.max_accel_m_s2
        elif a < -p.max_brake_m_s2:
            a = -p.max_brake_m_s2
        v = self.speed_m_s
        if v > 0.0:
            a -= p.rolling_resistance_m_s2
        v += a * dt_s
        if v < 0.0:
            v = 0.0
        self.speed_m_s = v
        r = v * self._tan_steer / self.wheelbase_m
        self.yaw_rate_rad_s = r
        h = self.heading_rad + r * dt_s
        self.heading_rad = h
        self.north_m += v * math.cos(h) * dt_s
        self.east_m += v * math.sin(h) * dt_s

    def centre(self) -> tuple[float, float]:
        """True (north_m, east_m) of the car's centre."""
        half = self.wheelbase_m / 2.0
        h = self.heading_rad
        return self.north_m + half * math.cos(h), self.east_m + half * math.sin(h)

    def body_point(self, forward_m: float, right_m: float) -> tuple[float, float]:
        """True (north_m, east_m) of a point given in the body frame from the centre."""
        h = self.heading_rad
        c, s = math.cos(h), math.sin(h)
        f = forward_m + self.wheelbase_m / 2.0
        return self.north_m + f * c - right_m * s, self.east_m + f * s + right_m * c

    def body_velocity(self, forward_m: float, right_m: float) -> tuple[float, float]:
        """True (v_north_m_s, v_east_m_s) of a body point: the axle's speed plus the turn."""
        h = self.heading_rad
        c, s = math.cos(h), math.sin(h)
        v, r = self.speed_m_s, self.yaw_rate_rad_s
        f = forward_m + self.wheelbase_m / 2.0
        # d/dt of (f c - right s, f s + right c) with dh/dt = r.
        return v * c + r * (-f * s - right_m * c), v * s + r * (f * c - right_m * s)


class Driver:
    """The speed loop, the heading loop and the path-following law, run at the control rate."""

    __slots__ = (
        "_heading_int",
        "_int_band",
        "_speed_int",
        "car",
        "heading_cmd_rad",
        "params",
        "speed_cmd_m_s",
    )

    def __init__(self, car: Car) -> None:
        self.car = car
        self.params = car.params
        self._speed_int = 0.0
        self._heading_int = 0.0
        self._int_band = math.radians(car.params.heading_int_band_deg)
        self.speed_cmd_m_s = 0.0
        self.heading_cmd_rad = car.heading_rad

    def control(
        self,
        dt_s: float,
        speed_target_m_s: float,
        path_heading_rad: float,
        curvature_1_m: float,
        cross_track_m: float,
        heading_rad: float,
        yaw_rate_rad_s: float,
        speed_m_s: float,
    ) -> None:
        """Set the car's steering and acceleration from measured heading, yaw rate and speed."""
        p = self.params
        car = self.car
        # Speed loop (PI); its integrator winds only while the car is asked to move.
        err_v = speed_target_m_s - speed_m_s
        if speed_target_m_s > 0.0:
            accel = p.speed_kp * err_v + self._speed_int + p.rolling_resistance_m_s2
            if -p.max_brake_m_s2 < accel < p.max_accel_m_s2:  # no wind-up while saturated
                self._speed_int = max(-1.0, min(1.0, self._speed_int + p.speed_ki * err_v * dt_s))
            car.accel_cmd_m_s2 = accel
        else:
            self._speed_int = 0.0
            car.accel_cmd_m_s2 = -p.max_brake_m_s2
        self.speed_cmd_m_s = speed_target_m_s
        if speed_m_s < 0.05:
            return  # steering a car that stands still only winds up the loop
        # Path following: line of sight to a point ahead on the path.
        lookahead = max(p.lookahead_min_m, p.lookahead_time_s * speed_m_s)
        # The centre slips sideways on a turn (its course is the heading plus atan(k L / 2)).
        slip = math.atan(curvature_1_m * car.wheelbase_m / 2.0)
        psi_cmd = path_heading_rad - slip - math.atan(cross_track_m / lookahead)
        self.heading_cmd_rad = psi_cmd
        # Heading loop: PID on heading, yaw-rate feedback as its derivative term.
        err = wrap_pi(psi_cmd - heading_rad)
        if abs(err) < self._int_band:
            self._heading_int = max(-0.2, min(0.2, self._heading_int + p.heading_ki * err * dt_s))
        rate_ref = speed_m_s * curvature_1_m
        steer_ff = math.atan(car.wheelbase_m * curvature_1_m)
        car.steer_cmd_rad = (
            steer_ff
            + p.heading_kp * err
            + self._heading_int
            - p.yaw_rate_kd * (yaw_rate_rad_s - rate_ref)
        )
