"""The station runtime: built in one place from one ``RuntimeConfig``, started, run, closed.

``build_runtime(config, engine)`` makes the station on the configured links and, each only when
configured, the recording (one session of everything the station hears, the pilot's records
included), the pilot (the cargo mission, on the station's links or through MAVSDK), its MAVSDK
backend, the survey service (``gcs.survey``: the pilot's survey kept on the platform, uploads
for the console and ``deckhand survey``) and the router to other ground stations
(``bridge.router``: one station link per endpoint); nothing is opened yet. ``Runtime.start()``
connects MAVSDK, opens the links, starts the recording, the survey service and the router;
``run_until(done)`` waits until ``done()`` says why to stop (or a stop event is set),
restarting the pilot's run after a fault when asked to; ``aclose()`` closes everything, in
order: the pilot and the tasks (the router's too), the survey service, MAVSDK, the station (so
the links' last events are recorded), the recording. ``async with`` does start and close.
``deckhand log`` is the runtime with a recording and no pilot; ``bridge`` and ``console`` add
the pilot; the demo points the links at its simulators. No Textual, no command line.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Coroutine
from dataclasses import dataclass, field, replace
from typing import Any, Literal, TypeVar

from sqlalchemy import Engine

from bridge.backends.base import VehicleBackend
from bridge.config import RecorderConfig, StationConfig
from bridge.mission import MissionConfig
from bridge.pilot.config import PilotConfig
from bridge.pilot.pilot import Pilot
from bridge.router.beacon import PlatformBeacon
from bridge.router.endpoint import EndpointSpec
from bridge.router.router import Router
from bridge.station.station import LinkSpec, Station
from gcs.handover import Flight
from gcs.runtime.recording import MissionRecording, latest_survey
from gcs.survey.service import SurveyService
from protocol import Survey

T = TypeVar("T")


class RuntimeConfigError(ValueError):
    """A configuration the runtime cannot be built from (the front ends' usage errors)."""


@dataclass(frozen=True, slots=True)
class RecordingSettings:
    """The recorded session: who records it, the recorder's knobs, the status line."""

    source: str
    recorder: RecorderConfig = field(default_factory=RecorderConfig)
    notes: str | None = None
    status_interval_s: float = 5.0


@dataclass(frozen=True, slots=True)
class PilotSettings:
    """The pilot and its mission. ``survey="saved"``: the newest survey in the database.

    The mission's link timing takes the platform link's own baud when it gives none.
    ``backend="mavsdk"`` flies through MAVSDK, which opens the vehicle link's URL itself (the
    station then does not open that link).
    """

    mission: MissionConfig
    pilot: PilotConfig = field(default_factory=PilotConfig)
    backend: Literal["pymavlink", "mavsdk"] = "pymavlink"
    survey: Survey | Literal["saved"] | None = "saved"


@dataclass(frozen=True, slots=True)
class RuntimeConfig:
    """Everything the runtime is made of; a consumer left None is not built."""

    links: tuple[LinkSpec, ...]
    station: StationConfig = field(default_factory=StationConfig)
    #: Whether the station watches its links for silence (the demo's virtual clock does not).
    station_silence: bool = True
    recording: RecordingSettings | None = None
    pilot: PilotSettings | None = None
    #: Other ground stations on the vehicle link (``--out``, ``[[out]]``): the router.
    endpoints: tuple[EndpointSpec, ...] = ()
    #: With endpoints and a platform link: the platform's own MAVLink system id (its beacon,
    #: ``bridge.router.beacon``); None: no beacon.
    platform_sysid: int | None = 17
    #: The beacon to the vehicle link as well (ArduPilot FOLLOW, FOLL_SYSID = the platform's
    #: id): with a platform link, the router runs even without endpoints.
    beacon_to_vehicle: bool = False


@dataclass(slots=True, eq=False)
class Runtime:
    """The station and what runs on it; every field but the station is optional."""

    station: Station
    recording: MissionRecording | None = None
    pilot: Pilot | None = None
    backend: VehicleBackend | None = None
    #: The survey service (with a pilot): keeps the pilot's survey on the platform.
    survey: SurveyService | None = None
    backend_url: str | None = None
    #: The router to the endpoints (when any are configured) and the platform's beacon.
    router: Router | None = None
    beacon: PlatformBeacon | None = None
    tasks: list[asyncio.Task[None]] = field(default_factory=list, init=False)
    _pilot_task: asyncio.Task[None] | None = field(default=None, init=False)
    _closed: bool = field(default=False, init=False)

    # --- life cycle -----------------------------------------------------------------------

    async def start(self) -> None:
        """Connect MAVSDK, open the links, start recording; on any failure close what opened.

        Raises ``LinkOpenError`` (MAVSDK's failure included) when a link cannot be opened.
        """
        try:
            if self.backend is not None and self.backend_url is not None:
                await _connect(self.backend, self.backend_url, self.vehicle_link)
            await self.station.start()  # first: a link that cannot open leaves no session
            if self.recording is not None:
                await self.recording.start()  # it subscribed when made: the links' opening too
            if self.survey is not None:
                self.survey.start()
            if self.router is not None:
                self.spawn(self.router.run(), "router")
            if self.beacon is not None:
                self.spawn(self.beacon.run(), "beacon")
        except BaseException:
            await self.aclose()
            raise

    def spawn(self, coro: Coroutine[Any, Any, None], name: str) -> asyncio.Task[None]:
        """Run ``coro`` as one of the runtime's tasks (cancelled by ``aclose``)."""
        task = asyncio.get_running_loop().create_task(coro, name=name)
        self.tasks.append(task)
        return task

    def start_pilot(self) -> asyncio.Task[None]:
        """Run the pilot on this loop (the mission waits for a start)."""
        pilot = self._the_pilot()
        self._pilot_task = self.spawn(pilot.run(), "pilot")
        return self._pilot_task

    def task_ended(self) -> bool:
        """A task of the runtime ended on its own."""
        return any(task.done() for task in self.tasks)

    def failed_task(self) -> BaseException | None:
        """The exception of a task that ended on its own, if any."""
        for task in self.tasks:
            if task.done() and not task.cancelled() and task.exception() is not None:
                return task.exception()
        return None

    async def run_until(
        self,
        done: Callable[[], T],
        stop: asyncio.Event | None = None,
        *,
        poll_s: float = 0.5,
        keep_pilot_running: bool = False,
    ) -> T | None:
        """Wait until ``done()`` is true (returned) or ``stop`` is set (None).

        ``keep_pilot_running``: the pilot's run ending by itself is a fault (the pilot's safe
        state) and it runs again: the supervisor never lets the helicopter fly unattended.
        """
        stop = stop or asyncio.Event()
        while not stop.is_set():
            why = done()
            if why:
                return why
            if keep_pilot_running:
                self._run_pilot_again()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), timeout=poll_s)
        return None

    def _run_pilot_again(self) -> None:
        task = self._pilot_task
        if task is None or not task.done():
            return
        exc = None if task.cancelled() else task.exception()
        self._the_pilot().fault("the pilot's run", exc or RuntimeError("it ended on its own"))
        self.tasks.remove(task)
        self.start_pilot()

    async def stop_tasks(self) -> None:
        """Stop the pilot and cancel the runtime's tasks (the links stay open)."""
        if self.pilot is not None:
            await self.pilot.stop()
        for task in self.tasks:
            task.cancel()
        await asyncio.gather(*self.tasks, return_exceptions=True)
        self.tasks = []

    async def aclose(self) -> None:
        """Close everything, in order: pilot and tasks, the survey service, MAVSDK, station,
        recording."""
        if self._closed:
            return
        self._closed = True
        await self.stop_tasks()
        if self.survey is not None:
            await self.survey.stop()
        if self.backend is not None:
            await self.backend.close()
        await self.station.stop()  # first, so the links' last events are recorded too
        if self.recording is not None:
            await self.recording.close()

    async def __aenter__(self) -> Runtime:
        await self.start()
        return self

    async def __aexit__(self, *_exc: object) -> None:
        await self.aclose()

    # --- what the front ends ask ------------------------------------------------------------

    def _the_pilot(self) -> Pilot:
        if self.pilot is None:
            raise RuntimeConfigError("this runtime has no pilot")
        return self.pilot

    @property
    def platform_link(self) -> str:
        return self._the_pilot().config.platform_link

    @property
    def vehicle_link(self) -> str:
        return self._the_pilot().config.vehicle_link


def build_runtime(config: RuntimeConfig, engine: Engine | None = None) -> Runtime:
    """The runtime of ``config``, not started; ``engine`` is where the recording writes (and
    where the pilot's saved survey is read). Raises ``RuntimeConfigError``."""
    links = config.links
    backend: VehicleBackend | None = None
    backend_url = None
    if config.pilot is not None:
        links, backend, backend_url = _pilot_links(config.pilot, links)
    station = _station(config, _endpoint_links(config, links))
    needs_engine = config.recording is not None or (
        config.pilot is not None and config.pilot.survey == "saved"
    )
    if needs_engine and engine is None:
        raise RuntimeConfigError("recording and the saved survey need a database")
    recording = None
    if config.recording is not None and engine is not None:
        recording = _recording(config.recording, engine, station)
    pilot = survey = None
    if config.pilot is not None:
        pilot = _pilot(config.pilot, station, backend, engine)
        if recording is not None:
            recording.attach(pilot)
        flight = Flight(station, pilot)
        survey = SurveyService(
            station, engine, config.pilot.pilot.platform_link, flight, pilot=pilot
        )
    router = _router(config, station, pilot)
    return Runtime(
        station, recording, pilot, backend, survey, backend_url=backend_url, router=router,
        beacon=_beacon(config, station, router),
    )  # fmt: skip


def _beacon(
    config: RuntimeConfig, station: Station, router: Router | None
) -> PlatformBeacon | None:
    platform = [s.name for s in station.specs if s.role == "platform"]
    if router is None or not platform or config.platform_sysid is None:
        return None
    return PlatformBeacon(
        station, platform[0], router, system_id=config.platform_sysid,
        to_vehicle=config.beacon_to_vehicle,
    )  # fmt: skip


def _endpoint_links(config: RuntimeConfig, links: tuple[LinkSpec, ...]) -> tuple[LinkSpec, ...]:
    """The station's links with one ``endpoint`` link per endpoint (none: unchanged)."""
    if not config.endpoints:
        return links
    if not any(lk.role == "vehicle" for lk in links):
        why = "no vehicle link" if config.pilot is None else "MAVSDK holds the vehicle link"
        raise RuntimeConfigError(f"--out needs the vehicle link on the station ({why})")
    names = {lk.name for lk in links}
    for e in config.endpoints:
        if e.name in names:
            raise RuntimeConfigError(f"--out: the name {e.name!r} is taken by another link")
        names.add(e.name)
    return links + tuple(LinkSpec(e.name, e.url, "endpoint") for e in config.endpoints)


def _beacons_to_vehicle(config: RuntimeConfig, station: Station) -> bool:
    """The beacon goes to the vehicle link: asked, with a platform id and a platform link."""
    if not config.beacon_to_vehicle or config.platform_sysid is None:
        return False
    if not any(s.role == "vehicle" for s in station.specs):
        raise RuntimeConfigError("--beacon-to-vehicle needs the vehicle link on the station")
    return any(s.role == "platform" for s in station.specs)


def _router(config: RuntimeConfig, station: Station, pilot: Pilot | None) -> Router | None:
    if not config.endpoints and not _beacons_to_vehicle(config, station):
        return None
    from bridge.router.pilot_guard import PilotGuard

    if pilot is None:
        vehicle = next(s.name for s in station.specs if s.role == "vehicle")
        return Router(station, vehicle, config.endpoints)
    own = (pilot.config.system_id, pilot.config.component_id)
    return Router(
        station, pilot.config.vehicle_link, config.endpoints, own=own, guard=PilotGuard(pilot),
        vehicle_key=pilot.config.signing_key,
    )  # fmt: skip


def _pilot_links(
    settings: PilotSettings, links: tuple[LinkSpec, ...]
) -> tuple[tuple[LinkSpec, ...], VehicleBackend | None, str | None]:
    """The station's links, MAVSDK and its URL: MAVSDK takes the vehicle link for itself."""
    names = {lk.name: lk for lk in links}
    want = {"platform": settings.pilot.platform_link, "vehicle": settings.pilot.vehicle_link}
    for role, name in want.items():
        if name not in names or names[name].role != role:
            raise RuntimeConfigError(f"the pilot needs a {role} link named {name!r}")
    if settings.backend == "pymavlink":
        return links, None, None
    from bridge.backends.mavsdk_backend import MavsdkBackend
    from bridge.pilot.options import ChoiceError, mavsdk_url

    vehicle = names[settings.pilot.vehicle_link]
    try:
        url = mavsdk_url(vehicle.url, vehicle.baud)
    except ChoiceError as e:
        raise RuntimeConfigError(str(e)) from None
    return tuple(lk for lk in links if lk is not vehicle), MavsdkBackend(), url


def _station(config: RuntimeConfig, links: tuple[LinkSpec, ...]) -> Station:
    s = config.station
    return Station(
        links,
        backoff=s.backoff(),
        stats_window_s=s.stats_window_s,
        heartbeat_timeout_s=s.heartbeat_timeout_s,
        serial_watch_s=s.serial_watch_s,
        silence_s=s.silence_s if config.station_silence else None,
        vehicle_system=s.vehicle_sysid,
    )


def _recording(settings: RecordingSettings, engine: Engine, station: Station) -> MissionRecording:
    r = settings.recorder
    return MissionRecording(
        engine, station, station.specs, source=settings.source, notes=settings.notes,
        commit_interval_s=r.commit_interval_s, record_raw=r.record_raw,
        queue_size=r.queue_size, status_interval_s=settings.status_interval_s,
        max_backlog_rows=r.max_backlog_rows, max_backlog_s=r.max_backlog_s,
    )  # fmt: skip


def _pilot(
    settings: PilotSettings,
    station: Station,
    backend: VehicleBackend | None,
    engine: Engine | None,
) -> Pilot:
    mission = settings.mission
    timing = mission.guidance.timing
    if timing.platform_baud is None:
        baud = station.links[settings.pilot.platform_link].baud
        guidance = replace(mission.guidance, timing=replace(timing, platform_baud=baud))
        mission = replace(mission, guidance=guidance)
    survey = settings.survey
    if survey == "saved":
        survey = latest_survey(engine) if engine is not None else None
    return Pilot(station, mission, survey, settings.pilot, backend=backend)


async def _connect(backend: VehicleBackend, url: str, link: str) -> None:
    """MAVSDK connected to ``url``; ``LinkOpenError`` when it cannot be."""
    from bridge.backends.base import BackendError
    from bridge.backends.mavsdk_backend import MavsdkBackend
    from bridge.links import LinkOpenError

    assert isinstance(backend, MavsdkBackend)
    try:
        await backend.connect(url)
    except BackendError as e:
        raise LinkOpenError(f"{link}: {e}") from None
