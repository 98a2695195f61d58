"""The mission against the real simulators, in one process, on plain ``now`` floats.

The simulated platform (sim_vehicle.platform) and helicopter (sim_vehicle.heli) are sans-IO,
so this loop steps both at the physics rate and carries their traffic: TARGETS and STATUS
messages to the mission, the mission's commands through ``CommandEncoder`` as MAVLink bytes
into the helicopter, and its answers back through ``events_from_mavlink``. No sockets, no
clock: a whole cargo run takes seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance.targeting import GuidanceConfig
from bridge.guidance.track import LinkTiming
from bridge.mission import Mission, MissionConfig, OperatorAction, Phase, Record
from bridge.mission.commands import Command
from bridge.mission.events import Event, StatusIn, SurveyIn, TargetsIn
from bridge.mission.vehicle_events import events_from_mavlink
from bridge.pilot.mavlink_side import CommandEncoder
from protocol.geodesy import local_offset
from protocol.messages import Status, Survey, Targets
from sim_vehicle.heli.vehicle import SimVehicle
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.world import PlatformSim

SURVEY_ID = 5
DT = 0.005  # 200 Hz physics
TICK_EVERY = 10  # mission tick at 20 Hz


@dataclass
class SimRun:
    """One platform, one helicopter, one mission."""

    flavor: str = "ardupilot"
    compensate: bool = True
    course: str = "line"
    mission_kw: dict[str, Any] = field(default_factory=dict)
    heli_params: dict[str, float] = field(default_factory=dict)
    now: float = 0.0
    records: list[Record] = field(default_factory=list)
    errors_m: list[float] = field(default_factory=list)
    targets_cut: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        self.platform = PlatformSim(PlatformConfig(seed=3), build_course(self.course))
        offsets = self.platform.geometry.survey_offsets()
        self.platform.controller.apply_survey(Survey(SURVEY_ID, offsets))
        geo = self.platform.geometry
        home = (*self.platform.latlon(*self.platform.takeoff_ne_m), geo.ground_alt_m)
        self.heli = SimVehicle(self.flavor, home=home, deck=self.platform, params=self.heli_params)
        hook = self.heli.params["SIM_HOOK_M"]
        timing = LinkTiming(platform_baud=None, fix_latency_s=0.05)
        cfg = MissionConfig(
            flavor=self.flavor,  # type: ignore[arg-type]
            guidance=GuidanceConfig(timing=timing, compensate=self.compensate, hook_length_m=hook),
            deck_alt_m=geo.deck_alt_m,
            **self.mission_kw,
        )
        self.mission = Mission(cfg)
        self.mission.handle(SurveyIn(Survey(SURVEY_ID, offsets)), 0.0)
        self.gcs = mavlink.MAVLink(None, 255, 190)
        self.parser = mavlink.MAVLink(None)
        self.encoder = CommandEncoder(self.gcs, self.flavor)
        self._k = 0

    def start(self) -> None:
        self._commands(self.mission.handle(OperatorAction("start"), self.now))

    def step(self) -> None:
        self.now = self._k * DT
        events: list[Event] = []
        for frame in self.platform.step(self.now):
            events += self._platform_event(frame.link, frame.message)
        self.heli.step(self.now, DT)
        data = self.heli.tick(self.now)
        if self._k % 200 == 0:
            data += self.heli.feed(self.encoder.heartbeat().pack(self.gcs), self.now)
        events += self._vehicle_events(data)
        for ev in events:
            self._commands(self.mission.handle(ev, self.now))
        if self._k % TICK_EVERY == 0:
            self._commands(self.mission.tick(self.now))
        self._measure()
        self._k += 1

    def run_until(self, until: Phase | Callable[[SimRun], bool], max_s: float) -> None:
        """Step until the mission is in phase ``until`` (or ``until(self)``), or ``max_s``."""
        done = until if callable(until) else (lambda r: r.mission.phase is until)
        end = self.now + max_s
        while not done(self) and self.now < end:
            self.step()

    def _platform_event(self, link: int, msg: Any) -> list[Event]:
        cut = self.targets_cut
        if isinstance(msg, Targets) and link == 0:
            if cut is not None and cut[0] <= self.now < cut[1]:
                return []
            return [TargetsIn(msg, self.now)]
        if isinstance(msg, Status) and link == 1:
            return [StatusIn(msg, self.now)]
        return []

    def _vehicle_events(self, data: bytes) -> list[Event]:
        out: list[Event] = []
        for msg in self.parser.parse_buffer(data) or []:
            out += events_from_mavlink(msg, self.flavor, now=self.now)
        return out

    def _commands(self, commands: list[Command]) -> None:
        pending = list(commands)
        while pending:
            cmd = pending.pop(0)
            if isinstance(cmd, Record):
                self.records.append(cmd)
                continue
            for msg in self.encoder.encode(cmd, self.now):
                answer = self.heli.feed(msg.pack(self.gcs), self.now)
                for ev in self._vehicle_events(answer):
                    pending += self.mission.handle(ev, self.now)

    def _measure(self) -> None:
        """The hook's horizontal distance to the true point while working near the deck."""
        m = self.mission
        if m.phase not in (Phase.DESCEND, Phase.GRAB, Phase.RELEASE) or m.leg is None:
            return
        hook = self.heli.hook()
        lat0, lon0, _ = self.heli.home
        pn, pe = local_offset(lat0, lon0, *self.platform.point_positions()[m.leg.point - 1])
        self.errors_m.append(math.hypot(hook.north_m - pn, hook.east_m - pe))

    def names(self, kind: str | None = None) -> list[str]:
        return [r.name for r in self.records if kind is None or r.kind == kind]
