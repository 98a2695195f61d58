"""The station runtime on real links, shared by ``deckhand bridge`` and ``deckhand console``.

``add_mission_arguments`` adds the mission's options (mode, flavour, failsafe, geometry) and
the pilot's (``--backend``, ``--signing-key``, ``--fault-action``, ``--follow-beacon``,
``--vehicle-sysid``: ``bridge.pilot_options``; the last reaches the station through the
configuration); ``open_runtime(config, engine, ...)`` opens the configured links on one
station, starts the recorder (one session, mission events included), builds the pilot with
the newest survey saved in the database and starts the survey service (``gcs.survey``: it keeps
that survey on the platform). The caller runs ``pilot.run()`` and closes with
``close_runtime``; ``run_headless(rt, ...)`` keeps a runtime going without a front end (the
console's "keep running headless"). No Textual here: the daemon and the bridge import this
module.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from bridge.config import add_config_arguments, add_recorder_arguments
from bridge.pilot_options import add_pilot_arguments

if TYPE_CHECKING:
    from bridge.mission.config import FailsafeAction

#: --mode -> the flavour it implies (follow: either autopilot's own follow mode)
MODES: dict[str, str | None] = {"guided": "ardupilot", "offboard": "px4", "follow": None}


def add_mission_arguments(p: argparse.ArgumentParser) -> None:
    """Links, database, and how the mission flies (shared by the bridge and the console)."""
    add_config_arguments(p)
    add_recorder_arguments(p)
    p.add_argument("--mode", choices=tuple(MODES),
                   help="guided (ArduPilot), offboard (PX4), or follow (the autopilot's own "
                   "FOLLOW / AUTO.FOLLOW_TARGET fed FOLLOW_TARGET)")  # fmt: skip
    p.add_argument("--flavor", choices=("ardupilot", "px4"), help="the autopilot's rules")
    p.add_argument(
        "--missing-action",
        choices=("hold", "return", "land"),
        default="hold",
        help="what to do when targets are missing for 5 s (default hold)",
    )
    p.add_argument(
        "--platform-baud",
        type=int,
        metavar="N",
        help="baud of the platform's radio when the link is a network bridge to it "
        "(serial links use their own; for the latency compensation)",
    )
    p.add_argument("--hook-length", type=float, default=2.0, metavar="M",
                   help="hook below the helicopter's reference point, metres (2)")  # fmt: skip
    p.add_argument("--antenna-above-deck", type=float, default=1.0, metavar="M",
                   help="platform GPS antenna above the deck, metres (1)")  # fmt: skip
    add_pilot_arguments(p)


def flavor_of(args: argparse.Namespace) -> str:
    """The flavour from --flavor and --mode, which must agree."""
    from gcs.cli import UsageError

    by_mode = MODES.get(args.mode) if args.mode else None
    if args.flavor and by_mode and args.flavor != by_mode:
        raise UsageError(f"--mode {args.mode} is not a mode of {args.flavor}")
    return str(args.flavor or by_mode or "ardupilot")


def links_of(config: Any, command: str) -> tuple[Any, Any]:
    """The first platform link and the vehicle link of ``config`` (both must be there)."""
    from gcs.cli import UsageError

    platform = [lk for lk in config.links if lk.role == "platform"]
    vehicle = [lk for lk in config.links if lk.role == "vehicle"]
    if not platform or not vehicle:
        raise UsageError(f"the {command} needs both links: give --platform URL and --vehicle URL")
    return platform[0], vehicle[0]


def mission_config(args: argparse.Namespace, flavor: str, platform_baud: int | None) -> Any:
    """The mission as the command line sets it up."""
    from bridge.guidance.prediction import LinkTiming
    from bridge.guidance.targeting import GuidanceConfig
    from bridge.mission import MissionConfig

    timing = LinkTiming(platform_baud=platform_baud)
    return MissionConfig(
        flavor="px4" if flavor == "px4" else "ardupilot",
        control="follow" if getattr(args, "mode", None) == "follow" else "setpoints",
        guidance=GuidanceConfig(timing=timing, hook_length_m=args.hook_length),
        missing_action=args.missing_action,
        antenna_above_deck_m=args.antenna_above_deck,
    )


@dataclass(slots=True)
class Runtime:
    """What runs on real links: the station, its recording and the pilot."""

    station: Any  # bridge.station.Station
    recording: Any  # gcs.demo_recording.MissionRecording
    pilot: Any  # bridge.pilot.Pilot
    survey: Any  # gcs.survey.service.SurveyService
    platform_link: str
    vehicle_link: str
    tasks: list[asyncio.Task[Any]] = field(default_factory=list)


async def open_runtime(
    args: argparse.Namespace,
    config: Any,
    engine: Any,
    *,
    source: str,
    status_interval_s: float = 5.0,
) -> Runtime:
    """Open the links, start recording, build the pilot; raises ``LinkOpenError``.

    With ``--backend mavsdk`` the vehicle link's URL is MAVSDK's, not the station's.
    """
    from bridge.pilot import Pilot, PilotConfig
    from bridge.pilot_options import ChoiceError, pilot_choice
    from gcs.demo_recording import MissionRecording, latest_survey
    from gcs.handover import Flight
    from gcs.survey.service import SurveyService

    platform, vehicle = links_of(config, source)
    try:
        choice = pilot_choice(args, flavor_of(args))
    except ChoiceError as e:
        from gcs.cli import UsageError

        raise UsageError(str(e)) from None
    backend = None
    if choice.backend == "mavsdk":
        backend = await _mavsdk(vehicle)
        config = replace(config, links=tuple(lk for lk in config.links if lk is not vehicle))
    station = config.make_station()
    recording = MissionRecording(
        engine, station, config.links, source=source, record_raw=config.recorder.record_raw,
        commit_interval_s=config.recorder.commit_interval_s,
        queue_size=config.recorder.queue_size, status_interval_s=status_interval_s,
        max_backlog_rows=config.recorder.max_backlog_rows,
        max_backlog_s=config.recorder.max_backlog_s,
    )  # fmt: skip
    await station.start()
    baud = args.platform_baud or station.links[platform.name].baud
    pilot = Pilot(
        station,
        mission_config(args, flavor_of(args), baud),
        latest_survey(engine),
        PilotConfig(platform_link=platform.name, vehicle_link=vehicle.name,
                    follow_beacon=choice.follow_beacon, signing_key=choice.signing_key,
                    fault_action=config.pilot.fault_action),
        backend=backend,
    )  # fmt: skip
    await recording.start()
    recording.attach(pilot)
    survey = SurveyService(station, engine, platform.name, Flight(station, pilot), pilot=pilot)
    survey.start()
    return Runtime(station, recording, pilot, survey, platform.name, vehicle.name)


async def _mavsdk(vehicle: Any) -> Any:
    """MAVSDK connected to the vehicle link's URL; ``LinkOpenError`` when it cannot be."""
    from bridge.backends.base import BackendError
    from bridge.backends.mavsdk_backend import MavsdkBackend
    from bridge.links import LinkOpenError
    from bridge.pilot_options import mavsdk_url

    backend = MavsdkBackend()
    try:
        await backend.connect(mavsdk_url(vehicle.url, vehicle.baud))
    except BackendError as e:
        raise LinkOpenError(f"{vehicle.name}: {e}") from None
    return backend


def start_pilot(rt: Runtime) -> asyncio.Task[Any]:
    """Run the pilot on this loop (the mission waits for a start)."""
    task = asyncio.get_running_loop().create_task(rt.pilot.run(), name="pilot")
    rt.tasks.append(task)
    return task


async def run_headless(rt: Runtime, command: str, safe_action: FailsafeAction = "hold") -> None:
    """Fly on without a front end until SIGTERM or SIGINT, the mission's end or the pilot's.

    The pilot, the station and the recorder (with its status line in the log) go on as they
    are. A signal with the helicopter still flying hands it to the autopilot's ``safe_action``
    first (unless it was handed over already), and says what happened on one line.
    """
    from gcs.handover import Flight
    from gcs.live_recording import log

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    signals = (signal.SIGTERM, signal.SIGINT)
    for sig in signals:
        loop.add_signal_handler(sig, stop.set)
    rt.pilot.add_listener(lambda r: log.info("mission %s %s: %s", r.kind, r.name, r.detail))
    try:
        while not (stop.is_set() or rt.pilot.snapshot().finished or _ended(rt)):
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), timeout=0.5)
    finally:
        for sig in signals:
            loop.remove_signal_handler(sig)
    flight = Flight(rt.station, rt.pilot)
    if stop.is_set() and rt.pilot.handed_over is None and flight.airborne() is not None:
        line = await flight.hand_over(safe_action, reason=f"{command} stopped by a signal")
        print(f"deckhand {command}: {line}", file=sys.stderr, flush=True)


def _ended(rt: Runtime) -> bool:
    return any(task.done() for task in rt.tasks)


async def close_runtime(rt: Runtime) -> None:
    """Stop the survey service, the pilot, the station and the recording, in that order."""
    await rt.survey.stop()
    await rt.pilot.stop()
    for task in rt.tasks:
        task.cancel()
    await asyncio.gather(*rt.tasks, return_exceptions=True)
    if rt.pilot.backend is not None:
        await rt.pilot.backend.close()
    await rt.station.stop()
    await rt.recording.close()
