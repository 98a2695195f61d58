"""``deckhand bridge``: headless guidance and the cargo mission, recorded as the daemon records.

    deckhand bridge --platform URL --vehicle URL [--mode guided|offboard]
                    [--flavor ardupilot|px4] [--db URL] [--config FILE] [--start]

The station opens the platform link(s) and the vehicle link; the pilot flies the mission on
them (GUIDED set-points for ArduPilot, OFFBOARD for PX4; ``--mode`` picks the flavour's mode,
``--flavor`` the autopilot's rules, each implied by the other) with the newest survey saved
in the database, and everything (links, messages, the mission's states, alarms and operator
actions) is recorded into one session. ``--start`` starts the mission at once; otherwise the
pilot waits, streaming the GCS heartbeat, until SIGUSR1 starts it. SIGTERM and SIGINT stop the
run cleanly. The run also ends when the mission does; the exit status is 0 unless the mission
failed or the links could not be opened.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys
from typing import Any

from bridge.config import add_config_arguments

HELP = "headless guidance and cargo mission on real links, recorded as the daemon does"
MODES = {"guided": "ardupilot", "offboard": "px4"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config_arguments(p)
    p.add_argument("--mode", choices=tuple(MODES), help="guided (ArduPilot) or offboard (PX4)")
    p.add_argument("--flavor", choices=("ardupilot", "px4"), help="the autopilot's rules")
    p.add_argument("--start", action="store_true", help="start the mission at once")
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
    p.add_argument("--status-interval", type=float, default=5.0, metavar="S",
                   help="seconds between status lines (5)")  # fmt: skip
    p.add_argument("--log-format", choices=("kv", "json"), default="kv", help="log line format")


def flavor_of(args: argparse.Namespace) -> str:
    """The flavour from --flavor and --mode, which must agree."""
    from gcs.cli import UsageError

    by_mode = MODES.get(args.mode) if args.mode else None
    if args.flavor and by_mode and args.flavor != by_mode:
        raise UsageError(f"--mode {args.mode} is not a mode of {args.flavor}")
    return str(args.flavor or by_mode or "ardupilot")


def _links(config: Any) -> tuple[Any, Any]:
    from gcs.cli import UsageError

    platform = [lk for lk in config.links if lk.role == "platform"]
    vehicle = [lk for lk in config.links if lk.role == "vehicle"]
    if not platform or not vehicle:
        raise UsageError("the bridge needs both links: give --platform URL and --vehicle URL")
    return platform[0], vehicle[0]


def mission_config(args: argparse.Namespace, flavor: str, platform_baud: int | None) -> Any:
    from bridge.guidance.prediction import LinkTiming
    from bridge.guidance.targeting import GuidanceConfig
    from bridge.mission import MissionConfig

    timing = LinkTiming(platform_baud=platform_baud)
    return MissionConfig(
        flavor="px4" if flavor == "px4" else "ardupilot",
        guidance=GuidanceConfig(timing=timing, hook_length_m=args.hook_length),
        missing_action=args.missing_action,
        antenna_above_deck_m=args.antenna_above_deck,
    )


async def _run(args: argparse.Namespace, config: Any, engine: Any, flavor: str) -> int:
    from bridge.links import LinkOpenError
    from bridge.pilot import Pilot, PilotConfig
    from gcs.demo_recording import MissionRecording, latest_survey
    from gcs.storage.cmdutil import error
    from gcs.storage.live import log
    from gcs.storage.sessions import LinkSpec

    platform, vehicle = _links(config)
    station = config.make_station()
    specs = [LinkSpec(lk.name, lk.role, lk.url) for lk in config.links]
    recording = MissionRecording(
        engine, station, specs, source="bridge", record_raw=config.recorder.record_raw,
        commit_interval_s=config.recorder.commit_interval_s,
        queue_size=config.recorder.queue_size, status_interval_s=args.status_interval,
    )  # fmt: skip
    try:
        await station.start()
    except LinkOpenError as e:
        return error("bridge", str(e))
    baud = args.platform_baud or station.links[platform.name].baud
    survey = latest_survey(engine)
    pilot = Pilot(
        station,
        mission_config(args, flavor, baud),
        survey,
        PilotConfig(platform_link=platform.name, vehicle_link=vehicle.name),
    )
    await recording.start()
    recording.attach(pilot)
    pilot.add_listener(lambda r: log.info("mission %s %s: %s", r.kind, r.name, r.detail))
    if survey is None:
        log.warning("no survey saved in the database: the preflight waits for one")
    return await _fly(args, station, pilot, recording)


async def _fly(args: argparse.Namespace, station: Any, pilot: Any, recording: Any) -> int:
    from gcs.storage.live import log

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    loop.add_signal_handler(signal.SIGUSR1, pilot.start)
    task = loop.create_task(pilot.run())
    if args.start:
        pilot.start()
    while not stop.is_set() and not pilot.snapshot().finished and not task.done():
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), timeout=0.5)
    snap = pilot.snapshot()
    await pilot.stop()
    await asyncio.gather(task, return_exceptions=True)
    await station.stop()
    await recording.close()
    log.info("stopped phase=%s delivered=%d attempts=%d", snap.phase, snap.delivered, snap.attempts)
    return 1 if snap.phase == "failed" else 0


def run(args: argparse.Namespace) -> int:
    from sqlalchemy import exc

    from bridge.config import ConfigError, config_from_args
    from gcs.cli import UsageError
    from gcs.storage.cmdutil import error
    from gcs.storage.db import StorageError, describe_error, open_database
    from gcs.storage.logsetup import setup_logging

    flavor = flavor_of(args)
    try:
        config = config_from_args(args)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    _links(config)
    setup_logging(config.log_level, args.log_format)
    db = args.db or (config.database.url if args.config else None)
    try:
        engine = open_database(db)
    except StorageError as e:
        return error("bridge", str(e))
    try:
        return asyncio.run(_run(args, config, engine, flavor))
    except StorageError as e:
        return error("bridge", str(e))
    except exc.SQLAlchemyError as e:
        return error("bridge", f"database: {describe_error(e)}")
    finally:
        engine.dispose()
        sys.stderr.flush()
