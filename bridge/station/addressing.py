"""Whom a vehicle's message is for: MAVLink's addressing, in one place.

A message with a target is for that (system, component), 0 meaning everyone; one without is
for everyone. The pilot takes only what is for the bridge (``for_us``); the COMMAND_ACK part of
the vehicle state (``VehicleAck.addressed_to``), the hand-over's wait and the signing watch's
count of answers use the same rule (``addressed``).
"""

from __future__ import annotations

from typing import Any


def addressed(system: int, component: int, to: tuple[int, int] | None) -> bool:
    """MAVLink's addressing: a target system or component of 0 is everyone's."""
    return to is None or (system in (0, to[0]) and component in (0, to[1]))


def for_us(msg: Any, to: tuple[int, int] | None) -> bool:
    """Whether a vehicle's message is for the ground station ``to`` (system, component).

    A message with a target (COMMAND_ACK, MISSION_REQUEST_INT, MISSION_ITEM_INT, MISSION_ACK,
    PARAM_ACK_TRANSACTION...) is for its target, 0 meaning everyone; one without (HEARTBEAT,
    telemetry, STATUSTEXT, PARAM_VALUE, which the parameter protocol sends to every ground
    station so that all stay in step) is for everyone. An autopilot hears every ground station
    on a shared radio and ArduPilot routes an answer to wherever its target was heard, so a
    ground station sees answers meant for the others: only its own may move it.
    """
    system = getattr(msg, "target_system", None)
    if system is None:
        return True
    return addressed(int(system), int(getattr(msg, "target_component", 0)), to)
