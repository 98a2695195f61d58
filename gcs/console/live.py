"""The console's live backend: the station's events kept as views (no Textual here).

``StationBackend`` subscribes to a running ``Station``, keeps the latest platform messages, the
event log and the helicopter's track (the vehicle state's positions, ``VehicleMessage.update``:
the console decodes no MAVLink itself), and builds a ``ConsoleView`` on demand from those and
the station's own statistics and vehicle state. The mission (when guidance runs in this process)
and the recorder plug in through small callables, so the console works on the station alone.
"""

from __future__ import annotations

import asyncio
import bisect
import contextlib
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from bridge.station.station import LinkEvent, PlatformMessage, Station, VehicleMessage
from bridge.station.vehicle_state import Position, VehicleSnapshot
from gcs.console.backend import ACTIONS
from gcs.console.views import ConsoleView, HeliView, LinkView, MissionView, PlatformView
from protocol import Ack, Status, Targets

TRACK_POINTS = 300
TRACK_PERIOD_S = 0.2
EVENT_LINES = 200
#: The whole event log, for the summary at the mission's end (a long run's first lines go).
LOG_LINES = 20_000


def heli_view(snap: VehicleSnapshot, track: tuple[tuple[float, float], ...]) -> HeliView:
    """What the helicopter panel and the map need from the vehicle state."""
    hb, pos, gps, bat = snap.heartbeat, snap.position, snap.gps, snap.battery
    speed = None if pos is None else (pos.v_north_m_s**2 + pos.v_east_m_s**2) ** 0.5
    return HeliView(
        connected=hb is not None and not snap.heartbeat_lost,
        mode=hb.mode if hb is not None else "-",
        armed=hb.armed if hb is not None else False,
        position=None if pos is None else (pos.lat_deg, pos.lon_deg),
        rel_alt_m=None if pos is None else pos.alt_rel_m,
        ground_speed_m_s=speed,
        heading_deg=None if pos is None else pos.heading_deg,
        battery_pct=None if bat is None or bat.remaining_pct is None else float(bat.remaining_pct),
        battery_v=None if bat is None else bat.voltage_v,
        gps_fix=None if gps is None else gps.fix_type,
        gps_sats=None if gps is None else gps.satellites,
        heartbeat_age_s=snap.heartbeat_age_s,
        status_texts=tuple(s.text for s in snap.status_texts[-5:]),
        track=track,
    )


def _insert(lines: deque[str], times: deque[float], t: float, line: str) -> bool:
    """Put ``line`` at ``t``'s place in time order; True when it went before the newest."""
    if not times or t >= times[-1]:
        lines.append(line)
        times.append(t)
        return False
    if len(times) == times.maxlen:  # full: the oldest goes first, as an append would drop it
        lines.popleft()
        times.popleft()
    i = bisect.bisect_right(times, t)
    lines.insert(i, line)
    times.insert(i, t)
    return True


class StationBackend:
    """A ``ConsoleBackend`` over a running station."""

    def __init__(
        self,
        station: Station,
        *,
        db_url: str = "",
        recording: Callable[[], bool] | None = None,
        mission: Callable[[], MissionView] | None = None,
        actions: Callable[[str], str] | None = None,
        setpoint: Callable[[], tuple[float, float, float] | None] | None = None,
        clock: Callable[[], float] | None = None,
    ) -> None:
        self.station = station
        #: The time views are taken at: the station's clock unless given (snapshot tests).
        self.now: Callable[[], float] = clock or station.now
        #: The survey screen's backend, when the platform link can take a survey.
        self.survey: Any = None
        #: The flight's safety questions (``gcs.handover.Flight``), when a pilot flies here.
        self.flight: Any = None
        self._t0 = self.now()  # the event log counts seconds from here until the mission starts
        #: When the mission started, on the station's clock (None before): the log's zero.
        self.mission_start: Callable[[], float | None] = lambda: None
        self.db_url = db_url
        self._recording = recording or (lambda: False)
        self._mission = mission
        self._actions = actions
        self._setpoint = setpoint
        self.targets: Targets | None = None
        self.targets_t: float | None = None
        self.status: Status | None = None
        self.acks: deque[Ack] = deque(maxlen=20)
        self.events: deque[str] = deque(maxlen=EVENT_LINES)
        self._event_times: deque[float] = deque(maxlen=EVENT_LINES)
        self.events_total = 0
        #: Times a line went in before the newest (a late event): the event log redraws.
        self.events_reordered = 0
        #: Every line of the event log (up to ``LOG_LINES``), for the mission summary.
        self.log_lines: deque[str] = deque(maxlen=LOG_LINES)
        self._log_times: deque[float] = deque(maxlen=LOG_LINES)
        #: The mission's report once it has ended (None before): the console's summary.
        self.summary: Callable[[], dict[str, Any] | None] = lambda: None
        self.track: deque[tuple[float, float]] = deque(maxlen=TRACK_POINTS)
        self._track_t = float("-inf")
        self._listeners: list[Callable[[object, float], None]] = []
        self._task: asyncio.Task[None] | None = None
        self._sub: Any = None

    # --- feeding --------------------------------------------------------------------------

    def start(self) -> None:
        """Start consuming the station's events (call from the running loop)."""
        sub = self.station.subscribe(
            "console", maxsize=4096, kinds=[PlatformMessage, VehicleMessage, LinkEvent]
        )
        self._sub = sub
        self._task = asyncio.get_running_loop().create_task(self._consume(sub))

    async def stop(self) -> None:
        """Stop consuming and unsubscribe (the station runs on, headless, without us)."""
        if self._sub is not None:
            self._sub.close()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task

    def add_listener(self, fn: Callable[[object, float], None]) -> None:
        """Also hand every platform message to ``fn(msg, t)`` (the survey workflow)."""
        self._listeners.append(fn)

    async def _consume(self, sub: object) -> None:
        async for event in sub:  # type: ignore[attr-defined]
            self.on_event(event)

    def on_event(self, event: object) -> None:
        if isinstance(event, PlatformMessage):
            msg = event.msg
            if isinstance(msg, Targets):
                self.targets, self.targets_t = msg, event.t
            elif isinstance(msg, Status):
                self.status = msg
            elif isinstance(msg, Ack):
                self.acks.append(msg)
            for fn in self._listeners:
                fn(msg, event.t)
        elif isinstance(event, VehicleMessage):
            # the vehicle state's reading of a trusted message (None for another system's, or
            # for values refused: not the helicopter's track)
            pos = event.update
            if isinstance(pos, Position) and event.t - self._track_t >= TRACK_PERIOD_S:
                self._track_t = event.t
                self.track.append((pos.lat_deg, pos.lon_deg))
        elif isinstance(event, LinkEvent):
            detail = f": {event.detail}" if event.detail else ""
            self.log(event.t, f"{event.link} {event.kind}{detail}")

    def log(self, t: float, text: str) -> None:
        """Add a line to the event log, in the order of ``t`` (a late event, such as a link's
        through the station's queue, goes in before the newer lines)."""
        line = f"{self.stamp(t)}  {text}"
        if _insert(self.events, self._event_times, t, line):
            self.events_reordered += 1
        _insert(self.log_lines, self._log_times, t, line)
        self.events_total += 1

    def stamp(self, t: float) -> str:
        """The log's time of ``t``: ``T+`` seconds of mission time from the start on, before it
        seconds since the console opened (never negative)."""
        start = self.mission_start()
        if start is not None and t >= start:
            return f"T+{t - start:6.1f}"
        return f"  {max(t - self._t0, 0.0):6.1f}"

    # --- the ConsoleBackend protocol ------------------------------------------------------

    def view(self) -> ConsoleView:
        now = self.now()
        links = []
        for name, snap in self.station.stats(now).items():
            links.append(
                LinkView(
                    name=name,
                    role=snap.role,
                    url=self.station.links[name].url.text,
                    up=snap.up,
                    msgs_per_s=snap.msg_rate_hz,
                    bytes_per_s=snap.bytes_per_s,
                    loss_pct=snap.loss_pct,
                    crc_errors=snap.crc_errors,
                    age_s=snap.last_message_age_s,
                    invalid_values=snap.invalid_values,
                    sent_per_s=snap.sent_rate_hz,
                    refused=snap.refused,
                )
            )
        heli = heli_view(self.station.vehicle().snapshot(now), tuple(self.track))
        sp = self._setpoint() if self._setpoint is not None else None
        if sp is not None:
            heli = replace(heli, setpoint=(sp[0], sp[1]), setpoint_alt_m=sp[2])
        return ConsoleView(
            now=now,
            links=tuple(links),
            platform=self._platform_view(now),
            heli=heli,
            mission=self._mission() if self._mission is not None else MissionView(),
            recording=self._recording(),
            db_url=self.db_url,
            events=tuple(self.events),
            events_total=self.events_total,
            events_reordered=self.events_reordered,
        )

    def _platform_view(self, now: float) -> PlatformView:
        t, s = self.targets, self.status
        view = PlatformView()
        if t is not None and self.targets_t is not None:
            view = replace(
                view,
                points=t.points,
                heading_deg=t.heading_deg,
                v_north_m_s=t.v_north_m_s,
                v_east_m_s=t.v_east_m_s,
                age_s=now - self.targets_t,
            )
        if s is not None:
            view = replace(
                view,
                antenna=(s.antenna_lat_deg, s.antenna_lon_deg),
                antenna_alt_m=s.antenna_alt_m,
                takeoff=(s.takeoff_lat_deg, s.takeoff_lon_deg),
                fix_type=s.fix_type,
                satellites=s.satellites,
                hdop=s.hdop,
                survey_id=s.survey_id,
                survey_mode=s.survey_mode,
            )
        return view

    def act(self, action: str) -> str:
        title = ACTIONS.get(action, (action, False))[0]
        if self._actions is None:
            result = f"{title}: no mission runs in this console (guidance is not attached)"
        else:
            result = self._actions(action)
        self.log(self.now(), f"operator: {title} -> {result}")
        return result
