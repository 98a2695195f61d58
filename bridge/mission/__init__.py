"""The cargo mission: a pure state machine, events and ``now`` in, typed commands out."""

from __future__ import annotations

from bridge.mission.commands import (
    Arm,
    Command,
    Disarm,
    Gripper,
    Land,
    MotorInterlock,
    ReadParam,
    Record,
    RequestStreams,
    ReturnHome,
    SendSetPoint,
    SetMode,
    Takeoff,
)
from bridge.mission.config import MissionConfig
from bridge.mission.events import (
    CommandAck,
    Event,
    GripperOutcome,
    OperatorAction,
    StatusIn,
    SurveyIn,
    TargetsIn,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehicleParam,
    VehiclePosition,
    VehiclePrearm,
    VehicleText,
)
from bridge.mission.machine import Mission
from bridge.mission.phases import Leg, MissionReport, Phase

__all__ = [
    "Arm",
    "Command",
    "CommandAck",
    "Disarm",
    "Event",
    "Gripper",
    "GripperOutcome",
    "Land",
    "Leg",
    "Mission",
    "MissionConfig",
    "MissionReport",
    "MotorInterlock",
    "OperatorAction",
    "Phase",
    "ReadParam",
    "Record",
    "RequestStreams",
    "ReturnHome",
    "SendSetPoint",
    "SetMode",
    "StatusIn",
    "SurveyIn",
    "Takeoff",
    "TargetsIn",
    "VehicleEkf",
    "VehicleGps",
    "VehicleHeartbeat",
    "VehicleParam",
    "VehiclePosition",
    "VehiclePrearm",
    "VehicleText",
]
