"""``deckhand bridge``: headless guidance and the cargo mission, recorded as the daemon records.

    deckhand bridge --platform URL --vehicle URL [--mode guided|offboard|follow]
                    [--flavor ardupilot|px4] [--backend pymavlink|mavsdk]
                    [--signing-key FILE] [--vehicle-sysid N] [--fault-action hold|return|land]
                    [--db URL] [--config FILE] [--start]

The station opens the platform link(s) and the vehicle link; the pilot flies the mission on
them (GUIDED set-points for ArduPilot, OFFBOARD for PX4; ``--mode`` picks the flavour's mode,
``--flavor`` the autopilot's rules, each implied by the other) with the newest survey saved
in the database, and everything (links, messages, the mission's states, alarms and operator
actions) is recorded into one session. ``--start`` starts the mission at once; otherwise the
pilot waits, streaming the GCS heartbeat, until SIGUSR1 starts it. SIGTERM and SIGINT stop the
run cleanly. The run also ends when the mission has ended with the helicopter disarmed; the
exit status is 0 unless the mission failed, the links could not be opened, or the recording
lost rows (shed from a full backlog, or unwritten at close: one line says which). Nothing else
ends it: an internal fault (anything that raises inside the pilot, even its run ending) puts
the helicopter in the ``--fault-action`` safe state with the heartbeat going on, until a
signal stops the bridge.

``--backend mavsdk`` (PX4 only) flies the same mission through MAVSDK, which opens the vehicle
URL itself; ``--mode follow`` flies the legs in the autopilot's own follow mode fed
FOLLOW_TARGET; ``--signing-key FILE`` signs the vehicle link (pymavlink only) and prints the
one-line reason when the vehicle refuses our signature. The bridge flies one vehicle: the
first autopilot heard on the vehicle link, or system ``--vehicle-sysid N``; any other system
changes nothing and raises one alarm. See docs/guidance.md.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys
from typing import Any

from gcs.runtime import add_mission_arguments, flavor_of, links_of

HELP = "headless guidance and cargo mission on real links, recorded as the daemon does"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_mission_arguments(p)
    p.add_argument("--start", action="store_true", help="start the mission at once")
    p.add_argument("--status-interval", type=float, default=5.0, metavar="S",
                   help="seconds between status lines (5)")  # fmt: skip
    p.add_argument("--log-format", choices=("kv", "json"), default="kv", help="log line format")


async def _run(args: argparse.Namespace, config: Any, engine: Any) -> int:
    from bridge.links import LinkOpenError
    from gcs.commands.common import error
    from gcs.live_recording import log
    from gcs.runtime import open_runtime

    try:
        rt = await open_runtime(
            args, config, engine, source="bridge", status_interval_s=args.status_interval
        )
    except LinkOpenError as e:
        return error("bridge", str(e))
    pilot = rt.pilot
    pilot.add_listener(lambda r: log.info("mission %s %s: %s", r.kind, r.name, r.detail))
    pilot.add_listener(_tell_operator)
    if pilot.survey is None:
        log.warning(
            "no survey saved in the database: the preflight waits for one "
            "(save one with deckhand survey --import FILE, or the console's survey screen)"
        )
    return await _fly(args, rt.station, pilot, rt.recording)


def _tell_operator(record: Any) -> None:
    """Signing trouble and offboard loss are printed as one line, beside the log."""
    if record.kind == "alarm" and record.name in ("signing", "offboard lost"):
        print(f"deckhand bridge: {record.name}: {record.detail}", file=sys.stderr, flush=True)


async def _fly(args: argparse.Namespace, station: Any, pilot: Any, recording: Any) -> int:
    from gcs.live_recording import log

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    loop.add_signal_handler(signal.SIGUSR1, pilot.start)
    task = loop.create_task(pilot.run())
    if args.start:
        pilot.start()
    while not stop.is_set() and not _ended_on_the_ground(pilot):
        if task.done():
            task = _run_again(pilot, task)
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), timeout=0.5)
    snap = pilot.snapshot()
    await pilot.stop()
    await asyncio.gather(task, return_exceptions=True)
    await station.stop()
    await recording.close()
    log.info("stopped phase=%s delivered=%d attempts=%d", snap.phase, snap.delivered, snap.attempts)
    lost = recording.loss_line()
    if lost:
        from gcs.commands.common import error

        return error("bridge", lost)
    return 1 if snap.phase == "failed" else 0


def _ended_on_the_ground(pilot: Any) -> bool:
    """The mission is over and the helicopter disarmed: the bridge may stop on its own."""
    return bool(pilot.snapshot().finished and not pilot.mission.world.armed)


def _run_again(pilot: Any, task: asyncio.Task[None]) -> asyncio.Task[None]:
    """The pilot's run ended by itself: a fault (the safe state), and it runs again."""
    exc = None if task.cancelled() else task.exception()
    pilot.fault("the pilot's run", exc or RuntimeError("it ended on its own"))
    return asyncio.get_running_loop().create_task(pilot.run())


def run(args: argparse.Namespace) -> int:
    from bridge.config import ConfigError, config_from_args
    from bridge.pilot_options import ChoiceError, pilot_choice
    from gcs.cli import UsageError
    from gcs.commands.common import run_on_database
    from gcs.logsetup import setup_logging

    try:
        pilot_choice(args, flavor_of(args))
    except ChoiceError as e:
        raise UsageError(str(e)) from None
    try:
        config = config_from_args(args)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    links_of(config, "bridge")
    setup_logging(config.log_level, args.log_format)
    db = args.db or (config.database.url if args.config else None)
    return run_on_database("bridge", db, lambda engine: _run(args, config, engine))
