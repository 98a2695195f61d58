"""``deckhand console``: the operator console on real links.

    deckhand console --platform URL --vehicle URL [--db URL] [--config FILE]
                     [--mode guided|offboard] [--flavor ardupilot|px4] [--refresh-hz N]

The same station runtime as ``deckhand bridge`` (gcs/runtime.py): the links, the recorder
writing one session, and the pilot flying the cargo mission with the newest saved survey;
the mission waits for the operator (``m`` starts it, after a confirmation). The survey
screen (``s``) marks, saves and uploads a new survey over the platform link; it refuses to
start while the helicopter flies. Quitting with the helicopter flying asks first: hold,
return or land (handed to the autopilot, then the process exits), or keep running headless:
the console closes and the same runtime goes on as ``deckhand bridge`` would, printing its
status line, until SIGTERM or SIGINT. SIGTERM to the console hands a flying helicopter to
the ``--missing-action`` safe state before the exit. Textual is imported only when the console
runs.
"""

from __future__ import annotations

import argparse
import asyncio
import signal
import sys
from typing import Any

from gcs.runtime import add_mission_arguments, flavor_of, links_of

HELP = "the operator console on real links: links, map, mission controls, survey, recording"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_mission_arguments(p)
    p.add_argument("--refresh-hz", type=float, default=10.0, metavar="N",
                   help="screen refreshes per second (10)")  # fmt: skip


async def _run(args: argparse.Namespace, config: Any, engine: Any, db_url: str) -> int:
    from bridge.links import LinkOpenError
    from gcs.commands.common import error
    from gcs.console.app import make_app
    from gcs.console.pilot_backend import pilot_backend
    from gcs.runtime import close_runtime, open_runtime, start_pilot

    try:
        rt = await open_runtime(args, config, engine, source="console")
    except LinkOpenError as e:
        return error("console", str(e))
    start_pilot(rt)
    backend = pilot_backend(rt.station, rt.pilot, rt.survey, recording=rt.recording, db_url=db_url)
    backend.start()
    app = make_app(backend, args.refresh_hz)
    loop = asyncio.get_running_loop()
    loop.add_signal_handler(signal.SIGTERM, app.signalled, args.missing_action)
    try:
        await app.run_async()
        loop.remove_signal_handler(signal.SIGTERM)
        await backend.stop()
        if app.farewell:
            print(f"deckhand console: {app.farewell}", file=sys.stderr, flush=True)
        if app.headless:
            await _headless(args, config, rt)
    finally:
        await backend.stop()
        await close_runtime(rt)
    lost = rt.recording.loss_line()
    return error("console", lost) if lost else 0


async def _headless(args: argparse.Namespace, config: Any, rt: Any) -> None:
    """The console is gone; the same runtime flies on, logging as the bridge does."""
    from gcs.logsetup import setup_logging
    from gcs.runtime import run_headless

    setup_logging(config.log_level)
    await run_headless(rt, "console", args.missing_action)


def run(args: argparse.Namespace) -> int:
    from bridge.config import ConfigError, config_from_args
    from gcs.cli import UsageError
    from gcs.commands.common import error, run_on_database
    from gcs.storage.db import safe_url

    flavor_of(args)
    if not args.refresh_hz > 0:
        raise UsageError(f"--refresh-hz must be positive, got {args.refresh_hz:g}")
    try:
        config = config_from_args(args)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    links_of(config, "console")
    if not (sys.stdin.isatty() and sys.stdout.isatty()):
        return error("console", "needs a terminal (use deckhand bridge to run without one)")
    db = args.db or (config.database.url if args.config else None)
    return run_on_database(
        "console", db, lambda engine: _run(args, config, engine, safe_url(engine))
    )
