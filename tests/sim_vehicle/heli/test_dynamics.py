"""The helicopter's physics on its own: ground contact, rotor run-up, torque, mass, gusts."""

from __future__ import annotations

import math

from sim_vehicle.heli.dynamics import HeliDynamics, Wind

DT = 1.0 / 250.0


def run(h: HeliDynamics, seconds: float) -> None:
    for _ in range(int(seconds / DT)):
        h.step(DT)


def test_sits_still_on_the_ground_without_lift() -> None:
    h = HeliDynamics()
    h.rotor_cmd, h.collective = 1.0, 0.3  # below the hover collective
    h.cyclic_lon, h.pedal = 0.5, 0.5
    run(h, 5.0)
    assert h.on_ground and h.u == 0.0 and (h.n, h.e) == (0.0, 0.0)
    assert h.yaw == 0.0


def test_a_rotor_still_running_up_cannot_lift() -> None:
    h = HeliDynamics()
    h.collective = 0.9
    h.rotor_cmd = 0.5  # 0.25 of the thrust: less than the weight even at 0.9 collective
    run(h, 3.0)
    assert h.on_ground
    h.rotor_cmd = 1.0
    run(h, 3.0)
    assert not h.on_ground and h.u > 1.0


def test_cyclic_tilts_the_disc_with_a_lag_and_the_body_follows() -> None:
    h = HeliDynamics()
    h.rotor = h.rotor_cmd = 1.0
    h.u, h.on_ground, h.collective = 50.0, False, 0.5
    h.cyclic_lon = -0.5  # nose down
    h.step(DT)
    assert -0.075 < h.tilt_lon < 0.0  # not there yet: flapping lag
    run(h, 0.3)
    assert h.pitch < math.radians(-2.0) and h.q < 0.0


def test_main_rotor_torque_yaws_without_pedal() -> None:
    h = HeliDynamics()
    h.rotor = h.rotor_cmd = 1.0
    h.u, h.on_ground, h.collective = 50.0, False, 0.5
    run(h, 1.0)
    assert h.r < -0.5  # the fuselage turns against the rotor


def test_touchdown_is_detected_with_its_speed() -> None:
    h = HeliDynamics()
    h.u, h.on_ground, h.vu = 2.0, False, -1.0
    run(h, 2.0)
    assert h.on_ground and h.touchdowns == 1
    assert h.last_touchdown_m_s > 1.0


def test_a_bucket_makes_it_heavier() -> None:
    light, heavy = HeliDynamics(), HeliDynamics()
    for h in (light, heavy):
        h.rotor = h.rotor_cmd = 1.0
        h.u, h.on_ground, h.collective = 50.0, False, 0.5
        h.pedal = 0.15
    heavy.payload_kg = 2.0
    run(light, 1.0)
    run(heavy, 1.0)
    assert heavy.u < light.u - 0.5


def test_gusts_are_seeded() -> None:
    a, b, c = (Wind(gust_m_s=1.0, seed=s) for s in (7, 7, 8))
    for w in (a, b, c):
        for _ in range(1000):
            w.step(DT)
    assert a.velocity() == b.velocity() != c.velocity()
    assert 0.0 < abs(a.velocity()[0]) < 5.0


def test_wind_pushes_a_free_helicopter_downwind() -> None:
    h = HeliDynamics(wind=Wind(speed_m_s=5.0, from_deg=0.0))  # from the north
    h.rotor = h.rotor_cmd = 1.0
    h.u, h.on_ground, h.collective, h.pedal = 50.0, False, 0.5, 0.15
    run(h, 2.0)
    assert h.vn < -0.5
