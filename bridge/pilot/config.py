"""The pilot's own configuration: which links, its rates, its MAVLink identity, its safe state."""

from __future__ import annotations

from dataclasses import dataclass

from bridge.mission.config import FailsafeAction


@dataclass(frozen=True, slots=True)
class PilotConfig:
    """Which links the pilot uses, and its rates and MAVLink identity."""

    platform_link: str = "platform"
    vehicle_link: str = "vehicle"
    rate_hz: float = 20.0  # the platform's fix rate
    heartbeat_hz: float = 1.0
    system_id: int = 255
    component_id: int = 190
    follow_beacon: bool = False  # follow mode: GLOBAL_POSITION_INT as well as FOLLOW_TARGET
    signing_key: bytes | None = None  # sign the vehicle link (pymavlink path only)
    #: The safe state after an internal fault or a refused set-point.
    fault_action: FailsafeAction = "hold"

    def __post_init__(self) -> None:
        if self.fault_action not in ("hold", "return", "land"):
            raise ValueError(
                f"fault_action must be hold, return or land, got {self.fault_action!r}"
            )
