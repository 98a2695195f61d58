"""Guidance: target choice, latency compensation, safety gates and MAVLink set-points.

Pure functions and small stateful objects driven by the station: no I/O, no clock read; every
time is an argument. ``bridge.pilot.mavlink_side`` is the one place that knows MAVLink.
"""

from __future__ import annotations

from bridge.guidance.gates import GateConfig, GateVerdict, Geofence, JumpGate, max_jump_m
from bridge.guidance.setpoint import SetPoint
from bridge.guidance.targeting import Fix, Guidance, GuidanceConfig, PointState
from bridge.guidance.track import (
    LinkTiming,
    Motion,
    TurnRateEstimator,
    displacement_ne,
    transmission_time_s,
    velocity_ne,
)

__all__ = [
    "Fix",
    "GateConfig",
    "GateVerdict",
    "Geofence",
    "Guidance",
    "GuidanceConfig",
    "JumpGate",
    "LinkTiming",
    "Motion",
    "PointState",
    "SetPoint",
    "TurnRateEstimator",
    "displacement_ne",
    "max_jump_m",
    "transmission_time_s",
    "velocity_ne",
]
