"""Every parameter of a simulated platform run, with the defaults of the original design."""

from __future__ import annotations

from dataclasses import dataclass, field

from bridge.rig import FIX_LATENCY_S
from sim_vehicle.gps import QUALITIES
from sim_vehicle.platform.car import CarParams
from sim_vehicle.platform.controller import ControllerConfig
from sim_vehicle.platform.geometry import PlatformGeometry


@dataclass(frozen=True, slots=True)
class PlatformConfig:
    """The car, its GPS/INS, its course and its controller.

    ``physics_rate_hz`` must be a whole multiple of ``control_rate_hz`` and ``gps_rate_hz``,
    and ``gps_latency_s`` is rounded to whole physics steps.
    """

    geometry: PlatformGeometry = field(default_factory=PlatformGeometry)
    car: CarParams = field(default_factory=CarParams)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    speed_m_s: float = 2.0
    gps: str = "rtk"
    gps_latency_s: float = FIX_LATENCY_S  # the bridge's default fix latency too
    #: RTK float instead of fixed for this long after a dropout.
    gps_reconverge_s: float = 10.0
    ins_bias_deg: float = 0.15
    ins_noise_deg: float = 0.05
    physics_rate_hz: int = 200
    control_rate_hz: int = 50
    gps_rate_hz: int = 20
    #: Take-off point (north_m, east_m) from the course's origin; None: the nearest point
    #: due west of the origin that stays ``takeoff_clearance_m`` from the course.
    takeoff_ne_m: tuple[float, float] | None = None
    takeoff_clearance_m: float = 12.0
    #: Antenna height above a bucket point when it is set on one in survey mode.
    survey_pole_m: float = 0.1
    seed: int = 0

    def __post_init__(self) -> None:
        if self.gps not in QUALITIES:
            raise ValueError(f"gps quality must be one of {', '.join(QUALITIES)}, got {self.gps!r}")
        if not 0.0 < self.speed_m_s <= 5.0:
            raise ValueError(f"speed must be in (0, 5] m/s, got {self.speed_m_s:g}")
        if self.physics_rate_hz < 200:
            raise ValueError(f"physics rate must be at least 200 Hz, got {self.physics_rate_hz}")
        for name, rate in (("control", self.control_rate_hz), ("gps", self.gps_rate_hz)):
            if rate <= 0 or self.physics_rate_hz % rate:
                raise ValueError(f"{name} rate {rate} Hz must divide the physics rate")
        if not 0.0 <= self.gps_latency_s <= 1.0:
            raise ValueError(f"gps latency must be in [0, 1] s, got {self.gps_latency_s:g}")
