"""Whether the helicopter is flying, and handing it to its autopilot when the operator leaves.

``Flight(station, pilot)`` answers the console's two safety questions: ``airborne()`` (armed by
its heartbeat, or the mission in a flying phase: quitting asks first) and ``survey_refusal()``
(airborne, or a bucket on the hook: the survey must not start). ``hand_over(action)`` puts the
helicopter in its autopilot's hold, return or land (``Pilot.safe_state``) and waits, bounded on
the run's clock, for the vehicle to acknowledge the command (a COMMAND_ACK addressed to us) and
report that mode; it returns one line saying what happened (``hold: the helicopter reports
BRAKE`` once both came, ``..., no COMMAND_ACK`` when only the mode did). No Textual here:
the console, the demo, the headless run and ``deckhand bridge`` use it.
"""

from __future__ import annotations

import asyncio
from typing import Any, Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission import Phase
from bridge.mission.config import FailsafeAction
from bridge.mission.phases import FINAL_PHASES
from bridge.pilot.pilot import Pilot
from bridge.pilot.snapshot import carried_bucket
from bridge.station.station import Station, VehicleMessage
from bridge.station.vehicle_state import ACCEPTED_RESULTS, VehicleAck

#: Phases in which the helicopter is on the ground and not yet committed to flying.
GROUNDED: Final = frozenset({Phase.IDLE, Phase.PREFLIGHT, Phase.SET_GUIDED, Phase.ARMING})
HANDOVER_TIMEOUT_S: Final = 5.0
POLL_S: Final = 0.05
#: The modes a vehicle reports once it is in each safe state, by flavour.
SAFE_MODES: Final[dict[tuple[str, str], frozenset[str]]] = {
    ("ardupilot", "hold"): frozenset({"BRAKE", "LOITER", "POSHOLD"}),
    ("ardupilot", "return"): frozenset({"RTL", "SMART_RTL"}),
    ("ardupilot", "land"): frozenset({"LAND"}),
    ("px4", "hold"): frozenset({"AUTO.LOITER"}),
    ("px4", "return"): frozenset({"AUTO.RTL"}),
    ("px4", "land"): frozenset({"AUTO.LAND"}),
}
#: The MAV_CMD that carries each safe state (what its COMMAND_ACK answers).
SAFE_COMMANDS: Final[dict[str, int]] = {
    "hold": mavlink.MAV_CMD_DO_SET_MODE,
    "return": mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
    "land": mavlink.MAV_CMD_NAV_LAND,
}


class Flight:
    """The helicopter's flight as the station and the pilot know it."""

    def __init__(self, station: Station, pilot: Pilot) -> None:
        self.station = station
        self.pilot = pilot

    def armed(self) -> bool:
        """Armed by the vehicle's last heartbeat (the station's state, or the mission's)."""
        try:
            snap = self.station.vehicle(self.pilot.config.vehicle_link).snapshot(self.station.now())
        except KeyError:  # no vehicle link on the station (a library backend flies it)
            return bool(self.pilot.mission.world.armed)
        return snap.armed or bool(self.pilot.mission.world.armed)

    def airborne(self) -> str | None:
        """Why the helicopter counts as flying (``the helicopter is airborne (transit)``), or
        None when it is on the ground and disarmed."""
        mission = self.pilot.mission
        phase = mission.phase
        if phase not in GROUNDED and phase not in FINAL_PHASES:
            return f"the helicopter is airborne ({phase.value})"
        if self.armed():
            return f"the helicopter is armed ({mission.world.mode or phase.value})"
        return None

    def on_hook(self) -> int | None:
        """The bucket between its grab and its release, or None."""
        return carried_bucket(self.pilot.mission)

    def survey_refusal(self) -> str | None:
        """Why a survey may not start now (airborne; a bucket on the hook), or None."""
        reasons = [r for r in (self.airborne(), self._hook_reason()) if r]
        return "; ".join(reasons) or None

    def _hook_reason(self) -> str | None:
        bucket = self.on_hook()
        return None if bucket is None else f"bucket {bucket} is on the hook"

    async def hand_over(
        self,
        action: FailsafeAction,
        reason: str = "operator quit the console",
        timeout_s: float = HANDOVER_TIMEOUT_S,
    ) -> str:
        """Hand the helicopter to its autopilot's ``action`` and wait for it to say so."""
        link = self.pilot.config.vehicle_link
        sub = None
        if link in self.station.links:
            sub = self.station.subscribe(
                "handover", maxsize=1024, kinds=[VehicleMessage], links=[link]
            )
        try:
            self.pilot.safe_state(action, reason)
            return await self._await_answer(action, sub, timeout_s)
        finally:
            if sub is not None:
                sub.close()

    async def _await_answer(self, action: FailsafeAction, sub: Any, timeout_s: float) -> str:
        """Poll the mission's view of the mode and the link's COMMAND_ACKs until both answer
        (the mode alone where there is no link to read acknowledgements from), a refusal, or
        ``timeout_s``."""
        loop = asyncio.get_running_loop()
        modes = SAFE_MODES[(self.pilot.flavor, action)]
        ours = (self.pilot.config.system_id, self.pilot.config.component_id)
        deadline = loop.time() + timeout_s
        acked: int | None = None
        while True:
            mode = self.pilot.mission.world.mode
            result = _ack_result(sub, SAFE_COMMANDS[action], ours) if sub is not None else None
            acked = acked if result is None else result
            if acked is not None and acked not in ACCEPTED_RESULTS:
                return f"{action}: the helicopter refused it (MAV_RESULT {acked}), mode {mode}"
            late = loop.time() >= deadline
            if mode in modes and (acked is not None or sub is None or late):
                unacked = sub is not None and acked is None
                return f"{action}: the helicopter reports {mode}" + (
                    ", no COMMAND_ACK" if unacked else "")  # fmt: skip
            if late:
                break
            await asyncio.sleep(POLL_S)
        if acked is not None:
            return f"{action}: COMMAND_ACK accepted, mode {mode or 'unknown'} so far"
        return (
            f"{action}: sent, no answer from the helicopter within {timeout_s:g} s "
            f"(mode {mode or 'unknown'})"
        )


def _ack_result(sub: Any, command: int, ours: tuple[int, int]) -> int | None:
    """The result of the newest COMMAND_ACK for ``command`` addressed to ``ours`` queued on
    ``sub``, or None (the vehicle state's reading, ``VehicleMessage.update``: only the pinned
    vehicle's count; an answer to another ground station's command is not ours)."""
    result = None
    for event in sub.drain():
        ack = event.update
        if isinstance(ack, VehicleAck) and ack.command == command and ack.addressed_to(ours):
            result = ack.result
    return result
