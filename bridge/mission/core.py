"""The state every part of the mission shares, and the few verbs they all use."""

from __future__ import annotations

from bridge.guidance.targeting import Guidance
from bridge.mission.commands import Command, Record, RecordKind
from bridge.mission.config import MissionConfig
from bridge.mission.events import VehiclePosition
from bridge.mission.phases import Leg, MissionReport, Phase, legs_for
from bridge.mission.state import World


class Core:
    """Phase, world, legs and the output list; ``go``, ``record`` and command retries."""

    def __init__(self, cfg: MissionConfig, guidance: Guidance) -> None:
        self.cfg = cfg
        self.guidance = guidance
        self.world = World()
        self.phase = Phase.IDLE
        self.phase_since = 0.0
        self.now = 0.0
        self.out: list[Command] = []
        self.report = MissionReport()
        self.legs: tuple[Leg, ...] = legs_for(cfg.buckets)
        self.leg_index = 0
        self.airborne = False
        self.vehicle_lost = False
        self.home: VehiclePosition | None = None
        self._sent_at: float | None = None
        self._tries = 0

    @property
    def leg(self) -> Leg | None:
        """The leg being flown (None when all are done)."""
        return self.legs[self.leg_index] if self.leg_index < len(self.legs) else None

    def go(self, phase: Phase, why: str = "") -> None:
        """Enter ``phase`` (recorded as a state change)."""
        leg = self.leg
        where = f" bucket {leg.bucket} point {leg.point}" if leg and phase.value in _LEGGED else ""
        self.record("state", phase.value, (why + where).strip())
        self.phase = phase
        self.phase_since = self.now
        self._sent_at = None
        self._tries = 0
        self.on_enter(phase)

    def on_enter(self, phase: Phase) -> None:
        """Hook for what a phase does on entry."""

    def record(self, kind: RecordKind, name: str, detail: str = "") -> None:
        self.out.append(Record(self.now, kind, name, detail))
        if kind == "alarm":
            self.report.alarms += 1

    def alarm(self, name: str, detail: str = "") -> None:
        self.record("alarm", name, detail)

    def note(self, name: str, detail: str = "") -> None:
        self.record("info", name, detail)

    def retry(self, *commands: Command) -> bool:
        """Send ``commands`` now and again every retry period; False once attempts run out."""
        if self._sent_at is not None and self.now - self._sent_at < self.cfg.command_retry_s:
            return True
        if self._tries >= self.cfg.command_attempts:
            return False
        self._tries += 1
        self._sent_at = self.now
        self.out.extend(commands)
        return True

    def since(self) -> float:
        """Time spent in the current phase."""
        return self.now - self.phase_since


_LEGGED = frozenset({"transit", "align", "descend", "grab", "release", "climb"})
