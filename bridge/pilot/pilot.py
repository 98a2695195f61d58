"""The pilot: the cargo mission flown on a running station.

``Pilot(station, mission_config)`` subscribes to the station's platform and vehicle links,
turns their messages into mission events (a vehicle message's through the part of the vehicle
state it changed, ``bridge.mission.vehicle_events``), steps the mission with ``now`` = loop time
on every TARGETS (stamped with its arrival and size on the wire) and on a 20 Hz timer, and sends
the mission's commands and set-points: by default on the station's vehicle link
(``bridge.pilot.mavlink_side``, with the GCS HEARTBEAT at 1 Hz), or through a ``VehicleBackend``
such as MAVSDK (``bridge.pilot.backend_driver``). The survey service uploads the survey
(``gcs.survey.service``); the pilot flies with the one it holds (``set_survey``) and notes the
uploads among its records (``note``).

Everything runs under the supervisor (``bridge.pilot.supervisor``): a fault is one ``internal
fault`` alarm and the configured safe state (``PilotConfig.fault_action``). The last step before
a set-point leaves is the output guard (``bridge.guidance.gates.setpoint_problem``): one not
finite or outside the geofence is counted (``setpoints_refused``), not sent, and is one alarm
and the safe state. Operator actions are methods (``start``, ``pause``, ``resume``, ``skip``,
``abort``, ``arm``, ``disarm``; ``act(name)`` for the console). Every state change, alarm, note
and operator action is a ``Record`` for the listeners (``add_listener``), and so is what the
autopilot says (its STATUSTEXT, its refusals: ``bridge.pilot.vehicle_words``); ``snapshot()`` is
what the console draws.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections import deque
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.backends.base import OffboardLost, VehicleBackend
from bridge.clock import every
from bridge.guidance.gates import setpoint_problem
from bridge.guidance.latency import gps_time_s
from bridge.guidance.setpoint import SetPoint
from bridge.guidance.track import TARGETS_WIRE_BYTES
from bridge.links.events import ALARM_KINDS, LinkEvent
from bridge.mission import (
    Arm,
    Disarm,
    Event,
    Mission,
    MissionConfig,
    OperatorAction,
    Record,
    SendSetPoint,
    SetMode,
    StatusIn,
    SurveyIn,
    TargetsIn,
)
from bridge.mission.alarms import AlarmSet
from bridge.mission.commands import Command, Land, ReturnHome
from bridge.mission.config import FailsafeAction
from bridge.mission.events import GpsTime, OperatorKind
from bridge.mission.vehicle_events import mission_events
from bridge.pilot.backend_driver import BackendDriver
from bridge.pilot.config import PilotConfig
from bridge.pilot.link_alarms import LinkAlarms
from bridge.pilot.mavlink_side import MavlinkSide
from bridge.pilot.snapshot import PilotSnapshot, mission_snapshot
from bridge.pilot.supervisor import Supervisor
from bridge.pilot.vehicle_words import VehicleWords
from bridge.station.addressing import for_us
from bridge.station.station import PlatformMessage, Station, VehicleMessage
from protocol import Status, Survey, Targets

Listener = Callable[[Record], None]
ALARM_LINES = 8


class Pilot:
    """Runs one ``Mission`` on one station; ``run()`` until cancelled or ``stop()``."""

    def __init__(
        self,
        station: Station,
        mission_config: MissionConfig | None = None,
        survey: Survey | None = None,
        config: PilotConfig | None = None,
        backend: VehicleBackend | None = None,
    ) -> None:
        self.station = station
        self.config = c = config or PilotConfig()
        self.mission = Mission(mission_config)
        self.flavor = self.mission.cfg.flavor
        mav = mavlink.MAVLink(None, c.system_id, c.component_id)
        self.mav = mav
        self.vehicle = MavlinkSide(
            station, c.vehicle_link, mav, self.flavor, follow=self.mission.cfg.control == "follow",
            beacon=c.follow_beacon, signing_key=None if backend else c.signing_key,
        )  # fmt: skip
        self.encoder = self.vehicle.encoder
        self.backend = backend
        self.supervisor = Supervisor(self._on_fault)
        self.setpoints_refused = 0
        self.driver = (
            None if backend is None
            else BackendDriver(backend, self._apply_vehicle, station.now, self._offboard_lost,
                               on_fault=self.supervisor.fault)
        )  # fmt: skip
        self._offboard_was_lost = False
        self.survey = survey
        self.setpoint: SetPoint | None = None
        self.alarms: deque[str] = deque(maxlen=ALARM_LINES)  # the latest raised, as lines
        self.held = AlarmSet()  # the pilot's own held alarms: safe state, offboard lost
        self.records: list[Record] = []
        self._listeners: list[Listener] = []
        self._status: Status | None = None
        self._tasks: list[asyncio.Task[None]] = []
        self._vehicle_system: int | None = None
        self._link_alarms = LinkAlarms()
        self._words = VehicleWords()
        #: The safe state the helicopter was handed to (``safe_state``), or None.
        self.handed_over: FailsafeAction | None = None
        self._sub = station.subscribe(
            "pilot",
            maxsize=4096,
            kinds=[PlatformMessage, VehicleMessage, LinkEvent],
            links=[c.platform_link] if backend else [c.platform_link, c.vehicle_link],
        )
        if survey is not None:
            self._apply([SurveyIn(survey)], self.station.now())

    # --- life cycle -----------------------------------------------------------------------

    def add_listener(self, fn: Listener) -> None:
        """Call ``fn(record)`` for every state change, alarm, note and operator action."""
        self._listeners.append(fn)

    async def run(self) -> None:
        """Consume the station's events and keep the timers, until cancelled or ``stop()``.

        Every task runs under the supervisor (started again after a fault); ``run`` returns when
        the subscription ends (``stop``, or the station stopping), and may be called again
        after it was cancelled.
        """
        self.vehicle.start(self.station.now())
        loop = asyncio.get_running_loop()
        keep = self.supervisor.keep
        tick_s, beat_s = 1.0 / self.config.rate_hz, 1.0 / self.config.heartbeat_hz
        self._tasks = [
            loop.create_task(keep("station events", self._consume, may_end=True),
                             name="pilot-events"),
            loop.create_task(keep("mission tick", lambda: every(tick_s, self._tick)),
                             name="pilot-tick"),
            loop.create_task(keep("heartbeat", lambda: every(beat_s, self._heartbeat,
                                                             catch_up=False)),
                             name="pilot-heartbeat"),
        ]  # fmt: skip
        if self.driver is not None:
            self._tasks.append(loop.create_task(keep("backend", self.driver.run),
                                                name="pilot-backend"))  # fmt: skip
        try:
            done, _ = await asyncio.wait(self._tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in done:
                task.result()
        finally:
            await self._end_tasks()

    async def stop(self) -> None:
        """Cancel the timers and close the subscription."""
        self._sub.close()
        await self._end_tasks()

    async def _end_tasks(self) -> None:
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        self._tasks = []

    # --- operator -------------------------------------------------------------------------

    def start(self) -> None:
        self._operator("start")

    def pause(self) -> None:
        self._operator("pause")

    def resume(self) -> None:
        if self._offboard_was_lost and self.driver is not None:
            self._offboard_was_lost = False  # back into OFFBOARD before the legs go on
            self._send(SetMode("guided"), self.station.now())
            self._emit(self.held.clear(self.station.now(), "offboard lost", "resumed"))
        self._operator("resume")

    def skip(self) -> None:
        self._operator("skip")

    def abort(self) -> None:
        self._operator("abort")

    def arm(self) -> None:
        self._direct("arm", Arm())

    def disarm(self) -> None:
        self._direct("disarm", Disarm())

    def act(self, name: str) -> str:
        """A console action (``mission.start``, ``vehicle.arm``, ...); returns one line."""
        verb = name.split(".", 1)[-1]
        method = {
            "start": self.start, "pause": self.pause, "resume": self.resume, "skip": self.skip,
            "abort": self.abort, "arm": self.arm, "disarm": self.disarm,
        }.get(verb)  # fmt: skip
        if method is None:
            return f"unknown action {name!r}"
        before = len(self.records)
        method()
        said = self.records[before:]
        last = said[-1] if said else None
        if last is None:
            return "done"
        return f"{last.name}: {last.detail}" if last.detail else last.name

    def safe_state(self, action: FailsafeAction, reason: str) -> None:
        """Hand the helicopter to the autopilot's own safe mode now: hold, return or land.

        The mission stops commanding (no more set-points or mode changes that would fight the
        autopilot); the ground station's heartbeat goes on. Used when the pilot cannot go on
        flying: an internal fault, the operator quitting, a signal.
        """
        now = self.station.now()
        self.handed_over = action
        self._emit(Record(now, "alarm", "safe state", f"{action}: {reason}"))
        self.held.hold(now, "safe state", f"{action}: {reason}")
        command: Command = (
            SetMode("hold") if action == "hold" else ReturnHome() if action == "return" else Land()
        )
        self._send(command, now)

    def fault(self, where: str, exc: BaseException) -> None:
        """An exception from inside the pilot (or around it): see ``bridge.pilot.supervisor``."""
        self.supervisor.fault(where, exc)

    def _on_fault(self, where: str, text: str) -> None:
        self._emit(Record(self.station.now(), "alarm", "internal fault", f"{where}: {text}"))
        if self.handed_over is None:
            self.safe_state(self.config.fault_action, f"internal fault in {where}")

    def _operator(self, kind: OperatorKind) -> None:
        self._apply([OperatorAction(kind)], self.station.now())

    def _direct(self, verb: str, command: Command) -> None:
        now = self.station.now()
        self._emit(Record(now, "operator", verb, f"in {self.mission.phase.value}"))
        self._send(command, now)

    def _offboard_lost(self, event: OffboardLost) -> None:
        """The backend lost offboard control: alarm, and hold until the operator resumes."""
        now = self.station.now()
        self._offboard_was_lost = True
        self._emit(self.held.hold(now, "offboard lost", f"{event.reason}: paused, resume to "
                                  "re-enter OFFBOARD"))  # fmt: skip
        self._operator("pause")

    # --- what the console shows -----------------------------------------------------------

    def snapshot(self) -> PilotSnapshot:
        active = self.mission.alarms.lines() + self.held.lines()  # oldest first in each
        return mission_snapshot(self.mission, self.station.now(), self.setpoint, active)

    # --- events in ------------------------------------------------------------------------

    async def _consume(self) -> None:
        while True:
            try:
                first = await self._sub.get()
            except StopAsyncIteration:
                return
            for event in (first, *self._sub.drain()):
                self.supervisor.call("station event", self._on_station_event, event)

    def _on_station_event(self, event: object) -> None:
        now = self.station.now()
        if isinstance(event, PlatformMessage):
            self._apply(self._platform_events(event), now)
        elif isinstance(event, VehicleMessage):
            ours = (self.config.system_id, self.config.component_id)
            if not event.trusted or not for_us(event.msg, ours):
                return  # not the pinned vehicle's, bad values, or for another ground station
            self._note_vehicle(event.msg)
            self._apply_vehicle(mission_events(event.update, self.flavor), now)
        elif isinstance(event, LinkEvent) and event.kind in ALARM_KINDS:
            record = self._link_alarms.alarm(event)
            if record is not None:
                self._emit(record)

    def _platform_events(self, event: PlatformMessage) -> list[Event]:
        msg = event.msg
        if isinstance(msg, Targets):
            # The arrival stamp is the chunk's; the mission's link timing turns the size on
            # the wire into a transmission time (see ``link_timing``).
            return [TargetsIn(msg, event.t, TARGETS_WIRE_BYTES)]
        if isinstance(msg, Status):
            self._status = msg
            if not self.mission.cfg.guidance.timing.station_clock_synced:
                return [StatusIn(msg, event.t)]
            gps = GpsTime(gps_time_s(self.station.wall_time(event.t)), event.t)
            return [gps, StatusIn(msg, event.t)]
        return []

    def _note_vehicle(self, msg: Any) -> None:
        """Address our commands to the vehicle the station pinned (its first autopilot
        HEARTBEAT, or ``vehicle_system``): only its trusted messages reach here."""
        if self._vehicle_system is not None or msg.get_type() != "HEARTBEAT":
            return
        pin = self.station.vehicle(self.config.vehicle_link).pinned
        if pin is not None:
            self._vehicle_system = pin[0]
            self.vehicle.target(*pin)

    # --- stepping -------------------------------------------------------------------------

    def _apply(self, events: list[Event], now: float) -> None:
        self.supervisor.call("mission", self._step, events, now)

    def _apply_vehicle(self, events: list[Event], now: float) -> None:
        """The vehicle's events: its own words recorded (``vehicle_words``), then the mission."""
        if events:
            self.supervisor.call("vehicle words", self._record_words, events, now)
        self._apply(events, now)

    def _record_words(self, events: list[Event], now: float) -> None:
        for record in self._words.records(events, now):
            self._emit(record)

    def _step(self, events: list[Event], now: float) -> None:
        out: list[Command] = []
        for ev in events:
            out += self.mission.handle(ev, now)
        self._carry_out(out, now)

    def _tick(self, now: float) -> None:
        self.supervisor.call("mission tick", self._step_tick, now)

    def _step_tick(self, now: float) -> None:
        self._carry_out(self.mission.tick(now), now)

    def _carry_out(self, commands: list[Command], now: float) -> None:
        if self.handed_over is not None:
            commands = [c for c in commands if isinstance(c, Record)]
        for cmd in commands:
            if isinstance(cmd, Record):
                self._emit(cmd)
            else:
                self._send(cmd, now)

    def note(self, record: Record) -> None:
        """A record from beside the pilot (the survey service's uploads), to the listeners."""
        self._emit(record)

    def _emit(self, record: Record | None) -> None:
        if record is None:
            return  # an alarm already active, or one not active to clear
        self.records.append(record)
        if record.kind == "alarm":
            self.alarms.append(f"{record.name}: {record.detail}" if record.detail else record.name)
        for fn in self._listeners:
            self.supervisor.call("a record's listener", fn, record)

    def _send(self, cmd: Command, now: float) -> None:
        """Send one command; a set-point only past the output guard."""
        if isinstance(cmd, SendSetPoint):
            if not self._setpoint_allowed(cmd.setpoint, now):
                return
            self.setpoint = cmd.setpoint
        self.supervisor.call(f"sending {type(cmd).__name__}", self._transmit, cmd, now)

    def _setpoint_allowed(self, sp: SetPoint, now: float) -> bool:
        problem = setpoint_problem(sp, self.mission.geofence())
        if not problem:
            return True
        self.setpoints_refused += 1
        if self.setpoints_refused == 1:
            self._emit(Record(now, "alarm", "set-point refused", f"{problem}: not sent"))
        if self.handed_over is None:
            self.safe_state(self.config.fault_action, f"set-point refused ({problem})")
        return False

    def _transmit(self, cmd: Command, now: float) -> None:
        if self.driver is not None:
            self.driver.submit(cmd)
            return
        home = self.mission.home
        self.vehicle.send(cmd, now, None if home is None else home.alt_m)

    @property
    def sent(self) -> dict[str, int]:
        """Messages sent by type (pymavlink) or commands carried out by class (a backend)."""
        return self.vehicle.sent if self.driver is None else self.driver.sent

    @property
    def send_failures(self) -> int:
        return self.vehicle.send_failures

    def _heartbeat(self, now: float) -> None:
        if self.driver is not None:
            return  # the backend's library sends its own
        self.supervisor.call("heartbeat", self.vehicle.heartbeat, now)
        self.supervisor.call("signing watch", self._watch_signing, now)

    def _watch_signing(self, now: float) -> None:
        line = self.vehicle.tick(now)
        if line is not None:
            self._emit(Record(now, "alarm", "signing", line))

    # --- the survey on the platform -------------------------------------------------------

    def set_survey(self, survey: Survey) -> None:
        """Fly with these offsets from now on (the survey service keeps them on the platform)."""
        now = self.station.now()
        self.survey = survey
        self._emit(Record(now, "info", "survey", f"survey id {survey.survey_id} in use"))
        self._apply([SurveyIn(survey)], now)

    def survey_on_platform(self) -> bool:
        """Whether the platform's STATUS reports the survey the pilot holds."""
        s, v = self._status, self.survey
        return (
            s is not None
            and v is not None
            and s.survey_loaded
            and s.survey_id == (v.survey_id & 0xFF)
        )
