"""Step responses of every loop of the cascade, hover and take-off, on the pure objects."""

from __future__ import annotations

import math
from collections.abc import Callable

from sim_vehicle.heli.airframe import Airframe
from sim_vehicle.heli.autopilot import XY_ATT, XY_VEL, YAW_RATE, Z_VEL, Autopilot, Target
from sim_vehicle.heli.dynamics import HeliDynamics, Wind
from sim_vehicle.heli.params import Params

DT = 1.0 / 250.0


def hovering(wind: Wind | None = None) -> tuple[HeliDynamics, Autopilot, Target]:
    h = HeliDynamics(Airframe(), wind)
    h.rotor = h.rotor_cmd = 1.0
    h.u, h.on_ground = 10.0, False
    return h, Autopilot(Params("ardupilot")), Target(up_m=10.0)


def fly(
    h: HeliDynamics, ap: Autopilot, t: Target, seconds: float, probe: Callable[[], float]
) -> list[float]:
    out = []
    for _ in range(int(seconds / DT)):
        ap.step(h, t, DT)
        h.step(DT)
        out.append(probe())
    return out


def settles(trace: list[float], goal: float, tol: float, within_s: float) -> bool:
    """The trace stays within ``tol`` of ``goal`` from ``within_s`` on."""
    return all(abs(x - goal) <= tol for x in trace[int(within_s / DT) :])


def overshoot(trace: list[float], start: float, goal: float) -> float:
    sign = 1.0 if goal > start else -1.0
    return max(0.0, max(sign * (x - goal) for x in trace)) / abs(goal - start)


def test_rate_loop_step() -> None:
    h, ap, _ = hovering()
    trace = []
    for _ in range(int(0.8 / DT)):
        ap.step_rates(h, -0.3, 0.3, DT)
        h.step(DT)
        trace.append((h.p, h.q))
    assert settles([q for _, q in trace], 0.3, 0.05, 0.3)
    assert settles([p for p, _ in trace], -0.3, 0.05, 0.3)
    assert overshoot([q for _, q in trace], 0.0, 0.3) < 0.2


def test_attitude_loop_step() -> None:
    h, ap, t = hovering()
    t.xy, t.pitch_rad = XY_ATT, math.radians(-8.0)
    trace = fly(h, ap, t, 2.0, lambda: h.pitch)
    assert settles(trace, t.pitch_rad, math.radians(0.8), 1.0)
    assert overshoot(trace, 0.0, t.pitch_rad) < 0.15


def test_velocity_loop_step() -> None:
    h, ap, t = hovering()
    t.xy, t.v_east_m_s = XY_VEL, 2.0
    trace = fly(h, ap, t, 8.0, lambda: h.ve)
    assert settles(trace, 2.0, 0.1, 3.0)
    assert overshoot(trace, 0.0, 2.0) < 0.15
    assert abs(h.u - 10.0) < 0.2  # height held through the acceleration


def test_position_loop_step() -> None:
    h, ap, t = hovering()
    t.north_m, t.east_m = 5.0, -3.0
    trace = fly(h, ap, t, 12.0, lambda: math.hypot(h.n - 5.0, h.e + 3.0))
    assert settles(trace, 0.0, 0.1, 6.0)
    along = fly(h, ap, Target(up_m=10.0), 12.0, lambda: h.n)
    assert overshoot(along, 5.0, 0.0) < 0.15


def test_heading_loop_step() -> None:
    h, ap, t = hovering()
    t.yaw_rad = math.radians(90.0)
    trace = fly(h, ap, t, 6.0, lambda: h.yaw)
    assert settles(trace, t.yaw_rad, math.radians(2.0), 2.5)
    assert overshoot(trace, 0.0, t.yaw_rad) < 0.1
    assert math.hypot(h.n, h.e) < 0.2


def test_heading_wraps_the_short_way() -> None:
    h, ap, t = hovering()
    h.yaw = math.radians(170.0)
    t.yaw_rad = math.radians(-170.0)
    trace = fly(h, ap, t, 4.0, lambda: abs(h.yaw))
    assert min(trace) > math.radians(150.0)  # never swung through zero
    assert abs(abs(h.yaw) - math.radians(170.0)) < math.radians(2.0)


def test_yaw_rate_mode_turns_at_the_rate_asked() -> None:
    h, ap, t = hovering()
    t.yaw_mode, t.yaw_rate_rad_s = YAW_RATE, 0.5
    trace = fly(h, ap, t, 4.0, lambda: h.r)
    assert settles(trace, 0.5, 0.05, 2.0)


def test_height_loop_step_and_climb_rate_limit() -> None:
    h, ap, t = hovering()
    t.up_m = 15.0
    climb = fly(h, ap, t, 10.0, lambda: h.vu)
    assert max(climb) <= ap.climb_max * 1.1
    assert abs(h.u - 15.0) < 0.05
    t.z, t.v_up_m_s = Z_VEL, -1.0
    sink = fly(h, ap, t, 3.0, lambda: h.vu)
    assert settles(sink, -1.0, 0.1, 2.0)


def test_take_off_to_10_m_does_not_overshoot_10_percent() -> None:
    h = HeliDynamics()
    ap = Autopilot(Params("ardupilot"))
    h.rotor = h.rotor_cmd = 1.0
    t = Target(up_m=10.0)
    trace = fly(h, ap, t, 15.0, lambda: h.u)
    assert not h.on_ground
    assert max(trace) <= 11.0
    assert abs(trace[-1] - 10.0) < 0.05


def test_hover_holds_within_5_cm_in_still_air() -> None:
    h = HeliDynamics()
    ap = Autopilot(Params("ardupilot"))
    h.rotor = h.rotor_cmd = 1.0
    t = Target(up_m=10.0)
    fly(h, ap, t, 10.0, lambda: 0.0)  # take off and settle
    dev = fly(h, ap, t, 60.0, lambda: math.sqrt(h.n**2 + h.e**2 + (h.u - 10.0) ** 2))
    assert max(dev) < 0.05


def test_hover_recovers_a_bucket_on_the_hook() -> None:
    h, ap, t = hovering()
    fly(h, ap, t, 2.0, lambda: 0.0)
    h.payload_kg = 1.5
    sag = fly(h, ap, t, 10.0, lambda: h.u)
    assert min(sag) > 9.7  # the climb-rate integrator picks up the extra weight
    assert abs(sag[-1] - 10.0) < 0.05


def test_hover_in_gusty_wind_stays_close() -> None:
    wind = Wind(speed_m_s=5.0, from_deg=45.0, gust_m_s=1.0, seed=3)
    h, ap, t = hovering(wind)
    fly(h, ap, t, 10.0, lambda: 0.0)
    dev = fly(h, ap, t, 30.0, lambda: math.hypot(h.n, h.e))
    assert max(dev) < 1.0
    assert max(dev) > 0.05  # the gusts do push it about


def test_tracks_a_target_moving_at_2_m_s() -> None:
    h, ap, t = hovering()
    t.v_north_m_s = 2.0
    err = []
    for i in range(int(20.0 / DT)):
        t.north_m = 2.0 * i * DT
        ap.step(h, t, DT)
        h.step(DT)
        err.append(abs(h.n - t.north_m))
    assert max(err[int(12.0 / DT) :]) < 0.05
