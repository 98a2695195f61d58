"""The router's view of the pilot: is the mission flying, in which mode, and who took over.

``PilotGuard(pilot)``: ``flying()`` while the mission is past IDLE and not finished;
``mission_mode()`` the mode its legs are flown in (GUIDED or FOLLOW, OFFBOARD or
AUTO.FOLLOW_TARGET: ``bridge.modes.MISSION_MODES``); ``taken_over(endpoint, what)`` is one
``taken over`` alarm naming the endpoint and the mission paused into HOLD (it stops steering:
the safety pilot has the helicopter; resume when it is given back); ``refused(endpoint, what)``
an ``endpoint refused`` alarm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from bridge.mission import Record
from bridge.mission.phases import FINAL_PHASES, Phase
from bridge.modes import MISSION_MODES

if TYPE_CHECKING:
    from bridge.pilot.pilot import Pilot


class PilotGuard:
    """The ``MissionGuard`` of one pilot."""

    def __init__(self, pilot: Pilot) -> None:
        self.pilot = pilot

    @property
    def flavor(self) -> str:
        return self.pilot.flavor

    def flying(self) -> bool:
        phase = self.pilot.mission.phase
        return phase is not Phase.IDLE and phase not in FINAL_PHASES

    def mission_mode(self) -> str:
        follow = self.pilot.mission.cfg.control == "follow"
        return MISSION_MODES[self.flavor]["follow" if follow else "guided"]

    def taken_over(self, endpoint: str, what: str) -> None:
        pilot = self.pilot
        now = pilot.station.now()
        pilot.note(Record(now, "alarm", "taken over", f"by endpoint {endpoint}: {what}"))
        if pilot.mission.phase is not Phase.HOLD:
            pilot.pause()

    def refused(self, endpoint: str, what: str) -> None:
        now = self.pilot.station.now()
        self.pilot.note(Record(now, "alarm", "endpoint refused", f"{endpoint}: {what}"))
