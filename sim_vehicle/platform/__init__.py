"""The simulated moving platform: the car, its GPS/INS and its controller.

``PlatformSim`` steps everything at a fixed rate and is the helicopter simulator's ``Deck``;
``run_platform`` (in ``sim_vehicle.platform.runner``) drives it on a clock and puts its frames
on links through the radio model.
"""

from sim_vehicle.platform.car import Car, CarParams, Driver
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.controller import (
    ControllerConfig,
    OutFrame,
    PlatformController,
    PlatformFix,
    Role,
)
from sim_vehicle.platform.courses import Course, CourseError, build_course
from sim_vehicle.platform.geometry import PlatformGeometry
from sim_vehicle.platform.world import PlatformSim

__all__ = [
    "Car",
    "CarParams",
    "ControllerConfig",
    "Course",
    "CourseError",
    "Driver",
    "OutFrame",
    "PlatformConfig",
    "PlatformController",
    "PlatformFix",
    "PlatformGeometry",
    "PlatformSim",
    "Role",
    "build_course",
]
