"""The simulated platform: car, course, GPS/INS, navigation and controller, stepped together.

``PlatformSim.step(now)`` advances everything by one physics step and returns the frames the
controller sends at that moment. The controls run every few physics steps and the GPS at its
own rate, all counted in whole steps so that a run repeats exactly for a seed. The simulator
is also the helicopter simulator's ``Deck``: the true bucket points, from the true car pose.

The car steers by what it measures, not by the truth: its position is the last fix moved to
the car's centre and dead-reckoned from speed and INS heading, as the original integrated
navigation did, so with plain GPS it wanders with its fix.
"""

from __future__ import annotations

import math
import random
from collections import deque

from protocol.geodesy import local_point
from sim_vehicle.gps import QUALITIES, GpsFix, GpsModel, InsHeading
from sim_vehicle.platform.car import Car, Driver
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.controller import OutFrame, PlatformController, PlatformFix, Role
from sim_vehicle.platform.courses import Course, build_course
from sim_vehicle.platform.path import Follower

Pose = tuple[float, float, float, float, float]  # rear-axle north, east, heading, speed, yaw rate


class PlatformSim:
    """One simulated platform; implements ``sim_vehicle.deck.Deck``."""

    def __init__(
        self,
        config: PlatformConfig | None = None,
        course: Course | None = None,
        roles: tuple[Role, ...] = ("heli", "gs"),
    ) -> None:
        self.config = cfg = config or PlatformConfig()
        self.course = course or build_course("line")
        self.geometry = geo = cfg.geometry
        self.rng = random.Random(cfg.seed)
        n0, e0, h0 = self.course.path.start()
        self.car = Car(cfg.car, geo.wheelbase_m, n0, e0, h0)
        self.driver = Driver(self.car)
        self.follower = Follower(self.course.path)
        self.gps = GpsModel(
            QUALITIES[cfg.gps],
            self.rng,
            rate_hz=cfg.gps_rate_hz,
            latency_s=cfg.gps_latency_s,
            reconverge_s=cfg.gps_reconverge_s,
        )
        self.ins = InsHeading(self.rng, bias_deg=cfg.ins_bias_deg, noise_deg=cfg.ins_noise_deg)
        self._points_body = geo.points_body()
        self.takeoff_ne_m = cfg.takeoff_ne_m or self._default_takeoff()
        self.controller = PlatformController(
            roles, geo.survey_offsets(), self.latlon(*self.takeoff_ne_m), cfg.controller
        )
        self.dt_s = 1.0 / cfg.physics_rate_hz
        self._ctrl_every = cfg.physics_rate_hz // cfg.control_rate_hz
        self._gps_every = cfg.physics_rate_hz // cfg.gps_rate_hz
        lag = round(cfg.gps_latency_s * cfg.physics_rate_hz)
        self._lag_steps = lag
        self._history: deque[Pose] = deque(maxlen=lag + 1)
        self._k = 0
        self._t0: float | None = None
        self.time_s = 0.0
        self.nav_ne = (n0, e0)
        self.antenna_on: int | None = None
        self._motion_requested = True
        self.last_fix: GpsFix | None = None

    # --- positions ---------------------------------------------------------------------------

    def latlon(self, north_m: float, east_m: float) -> tuple[float, float]:
        """(lat, lon) of a local north/east position."""
        return local_point(self.course.origin_lat_deg, self.course.origin_lon_deg, north_m, east_m)

    def _default_takeoff(self) -> tuple[float, float]:
        samples = self.course.path.sample(0.5)
        clearance = self.config.takeoff_clearance_m
        east = 0.0
        while min(math.hypot(n, e - east) for n, e in samples) < clearance:
            east -= 1.0
        return (0.0, east)

    def _pose(self) -> Pose:
        c = self.car
        return (c.north_m, c.east_m, c.heading_rad, c.speed_m_s, c.yaw_rate_rad_s)

    def _at(
        self, pose: Pose, forward_m: float, right_m: float
    ) -> tuple[float, float, float, float]:
        """(north, east, v_north, v_east) of a body point at a stored pose."""
        n, e, h, v, r = pose
        c, s = math.cos(h), math.sin(h)
        f = forward_m + self.geometry.wheelbase_m / 2.0
        pn, pe = n + f * c - right_m * s, e + f * s + right_m * c
        return pn, pe, v * c + r * (-f * s - right_m * c), v * s + r * (f * c - right_m * s)

    # --- Deck --------------------------------------------------------------------------------

    def point_positions(self) -> tuple[tuple[float, float], ...]:
        """True (lat, lon) of bucket points 1..8, from the true car pose."""
        return tuple(self.latlon(*self.car.body_point(f, r)) for f, r in self._points_body)

    def velocity_ne(self) -> tuple[float, float]:
        """True velocity of the car's centre."""
        return self.car.body_velocity(0.0, 0.0)

    def point_velocities(self) -> tuple[tuple[float, float], ...]:
        """True velocity of each bucket point (the turn included)."""
        return tuple(self.car.body_velocity(f, r) for f, r in self._points_body)

    @property
    def deck_alt_m(self) -> float:
        return self.geometry.deck_alt_m

    def true_heading_deg(self) -> float:
        return math.degrees(self.car.heading_rad) % 360.0

    def centre_ne(self) -> tuple[float, float]:
        return self.car.centre()

    # --- survey mode -------------------------------------------------------------------------

    def set_antenna_on(self, point: int | None) -> None:
        """Set the antenna on bucket point 1..8 (survey mode, motion stops) or back on its mount
        (None: motion restarts)."""
        if point is not None and not 1 <= point <= len(self._points_body):
            raise ValueError(f"bucket point must be 1..{len(self._points_body)}, got {point}")
        self.antenna_on = point
        self.controller.survey_mode = point is not None
        self.set_motion(point is None)

    def set_motion(self, enabled: bool) -> None:
        """Let the car drive (True) or bring it to a stop and hold it (False)."""
        self._motion_requested = enabled
        self.controller.motion_enabled = enabled

    @property
    def motion_enabled(self) -> bool:
        return self._motion_requested

    @property
    def stepped(self) -> bool:
        """Whether ``step`` has been called (the first call fixes the start time)."""
        return self._t0 is not None

    @property
    def standing_still(self) -> bool:
        return self.car.speed_m_s == 0.0

    def set_gps_quality(self, name: str) -> None:
        """Switch the receiver to another fix quality: rtk, float, dgps or gps."""
        if name not in QUALITIES:
            raise ValueError(f"gps quality must be one of {', '.join(QUALITIES)}, got {name!r}")
        self.gps.set_quality(QUALITIES[name])

    def add_dropout(self, start_s: float, duration_s: float) -> None:
        """No GPS fix (and so no TARGETS) from ``start_s`` for ``duration_s`` of sim time."""
        self.gps.add_dropout(start_s, duration_s)

    # --- stepping ----------------------------------------------------------------------------

    def step(self, now: float) -> list[OutFrame]:
        """One physics step; ``now`` is the clock's time (the first call fixes the start)."""
        if self._t0 is None:
            self._t0 = now
            self.gps.clock_origin_s = now  # GPS time runs with the clock (sim_vehicle.gps)
        k = self._k
        t = self._t0 + k * self.dt_s
        self.time_s = t
        c = self.car
        self._history.append((c.north_m, c.east_m, c.heading_rad, c.speed_m_s, c.yaw_rate_rad_s))
        out: list[OutFrame] = []
        if k % self._gps_every == 0:  # STATUS is due only on the fix grid too
            out = self._gps_step(t, self._t0) + self.controller.poll(t)
        if k % self._ctrl_every == 0:
            self._control(self.dt_s * self._ctrl_every)
        self.car.step(self.dt_s)
        self._k = k + 1
        return out

    def _control(self, dt: float) -> None:
        car, ins = self.car, self.ins
        heading = ins.heading_rad(car.heading_rad)
        rate = ins.yaw_rate_rad_s(car.yaw_rate_rad_s)
        v = car.speed_m_s
        half = self.geometry.wheelbase_m / 2.0
        n, e = self.nav_ne
        vn = v * math.cos(heading) - rate * half * math.sin(heading)
        ve = v * math.sin(heading) + rate * half * math.cos(heading)
        self.nav_ne = (n + vn * dt, e + ve * dt)
        fol = self.follower
        fol.update(*self.nav_ne)
        target = self.config.speed_m_s if self._motion_requested else 0.0
        kappa = fol.curvature_1_m
        self.driver.control(dt, target, fol.heading_rad, kappa, fol.cross_track_m, heading, rate, v)

    def _gps_step(self, t: float, t0: float) -> list[OutFrame]:
        pose = self._history[0]  # the pose gps_latency_s ago (or the oldest there is)
        geo = self.geometry
        if self.antenna_on is None:
            f, r = geo.antenna
            alt = geo.antenna_alt_m
        else:
            f, r = self._points_body[self.antenna_on - 1]
            alt = geo.deck_alt_m + self.config.survey_pole_m
        n, e, vn, ve = self._at(pose, f, r)
        valid_s = (self._k - self._lag_steps) * self.dt_s  # sim time, counted in whole steps
        fix = self.gps.fix(valid_s, (n, e, alt), (vn, ve))
        self.last_fix = fix
        if fix is None:
            return self.controller.on_fix(None, t, self.gps.satellites // 3)
        heading = self.ins.heading_rad(pose[2])
        if self.antenna_on is None:
            self._nav_fix(fix, heading, t - t0)
        lat, lon = self.latlon(fix.north_m, fix.east_m)
        pfix = PlatformFix(
            lat,
            lon,
            fix.alt_m,
            fix.v_north_m_s,
            fix.v_east_m_s,
            math.degrees(heading),
            fix.gps_tow_ms,
            fix.fix_type,
            fix.satellites,
            fix.hdop,
        )
        return self.controller.on_fix(pfix, t)

    def _nav_fix(self, fix: GpsFix, heading_rad: float, t_rel: float) -> None:
        """Move the navigation position to the fix, carried to the car's centre and to now."""
        af, ar = self.geometry.antenna
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        lag = t_rel - fix.valid_time_s
        self.nav_ne = (
            fix.north_m - (af * c - ar * s) + fix.v_north_m_s * lag,
            fix.east_m - (af * s + ar * c) + fix.v_east_m_s * lag,
        )
