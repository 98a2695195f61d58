"""The airframe's physical constants: a small single-main-rotor helicopter with a tail rotor.

The figures are of the class of a 12 kg unmanned helicopter with a 1.8 m rotor (after the
identified hover models of Mettler, Tischler and Kanade for the Yamaha R-50, scaled down): they
are what the dynamics integrate, not what the autopilot knows.
"""

from __future__ import annotations

from dataclasses import dataclass

G_M_S2 = 9.80665


@dataclass(frozen=True, slots=True)
class Airframe:
    """Constants of the helicopter model (per-unit inputs: collective 0..1, pedal -1..1)."""

    mass_kg: float = 12.0
    #: thrust at full collective and nominal rotor speed, as a multiple of the empty weight
    thrust_max_ratio: float = 2.0
    #: heave damping Z_w: thrust lost per m/s of climb through the air, per kg (1/s)
    heave_damping_1_s: float = 0.7
    #: first-order lag of the rotor's tip-path plane (flapping), s
    flap_tau_s: float = 0.06
    #: largest cyclic disc tilt, rad (per-unit cyclic 1.0)
    cyclic_max_rad: float = 0.15
    #: pitch and roll angular acceleration per rad of disc tilt relative to the body (1/s^2)
    pitch_moment_1_s2: float = 80.0
    roll_moment_1_s2: float = 120.0
    #: the disc flaps back (and sideways) with airspeed: rad per m/s (speed stability)
    flap_back_rad_per_m_s: float = 0.004
    #: yaw angular acceleration per unit pedal, per unit collective (torque), damping
    yaw_pedal_1_s2: float = 20.0
    yaw_torque_1_s2: float = 6.0
    yaw_damping_1_s: float = 1.2
    #: rotor speed's first-order lag behind the governor's set-point, s
    rotor_tau_s: float = 0.6
    #: translational drag: linear (1/s) and quadratic (1/m) per unit mass
    drag_lin_1_s: float = 0.08
    drag_quad_1_m: float = 0.02
    #: correlation time of the gusts, s
    gust_tau_s: float = 2.0
