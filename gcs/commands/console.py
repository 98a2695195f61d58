"""``deckhand console``: the operator console on real links.

    deckhand console --platform URL --vehicle URL [--db URL] [--config FILE]
                     [--mode guided|offboard] [--flavor ardupilot|px4] [--refresh-hz N]

The same station runtime as ``deckhand bridge`` (gcs/runtime/): the links, the recorder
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
from typing import TYPE_CHECKING

from gcs.runtime.options import add_mission_arguments

if TYPE_CHECKING:
    from sqlalchemy import Engine

    from bridge.config import Config
    from bridge.mission.config import FailsafeAction
    from gcs.runtime.core import Runtime, RuntimeConfig

HELP = "the operator console on real links: links, map, mission controls, survey, recording"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_mission_arguments(p)
    p.add_argument("--refresh-hz", type=float, default=10.0, metavar="N",
                   help="screen refreshes per second (10)")  # fmt: skip


async def _run(
    args: argparse.Namespace, rc: RuntimeConfig, engine: Engine, db_url: str, log_level: str
) -> int:
    from bridge.links import LinkOpenError
    from gcs.commands.common import error
    from gcs.console.app import make_app
    from gcs.console.station_backend import pilot_backend
    from gcs.runtime.core import build_runtime

    rt = build_runtime(rc, engine)
    try:
        await rt.start()
    except LinkOpenError as e:
        return error("console", str(e))
    # the console's runtime has all three
    assert rt.pilot is not None and rt.recording is not None and rt.survey is not None
    safe_action = rt.pilot.mission.cfg.missing_action
    try:
        rt.start_pilot()
        backend = pilot_backend(rt.station, rt.pilot, rt.survey, recording=rt.recording,
                                db_url=db_url)  # fmt: skip
        backend.start()
        try:
            app = make_app(backend, args.refresh_hz)
            loop = asyncio.get_running_loop()
            loop.add_signal_handler(signal.SIGTERM, app.signalled, safe_action)
            await app.run_async()
            loop.remove_signal_handler(signal.SIGTERM)
            await backend.stop()
            if app.farewell:
                print(f"deckhand console: {app.farewell}", file=sys.stderr, flush=True)
            if app.headless:
                await _headless(rt, log_level, safe_action)
        finally:
            await backend.stop()
    finally:
        await rt.aclose()
    lost = rt.recording.loss_line()
    return error("console", lost) if lost else 0


async def _headless(rt: Runtime, log_level: str, safe_action: FailsafeAction) -> None:
    """The console is gone; the same runtime flies on, logging as the bridge does."""
    from gcs.logsetup import setup_logging
    from gcs.runtime.headless import run_headless

    setup_logging(log_level)
    await run_headless(rt, "console", safe_action)


def runtime_config(args: argparse.Namespace, config: Config) -> RuntimeConfig:
    """The console's runtime: the bridge's (links, one recording, the pilot)."""
    from gcs.runtime.options import runtime_config as from_args

    return from_args(args, config, source="console")


def run(args: argparse.Namespace) -> int:
    from bridge.config import ConfigError, config_from_args
    from gcs.cli import UsageError
    from gcs.commands.common import database_of, error, run_on_database
    from gcs.runtime.core import RuntimeConfigError
    from gcs.runtime.options import flavor_of, links_of
    from gcs.storage.db import safe_url

    try:
        flavor_of(args)
        if not args.refresh_hz > 0:
            raise UsageError(f"--refresh-hz must be positive, got {args.refresh_hz:g}")
        config = config_from_args(args)
        links_of(config, "console")
        if not (sys.stdin.isatty() and sys.stdout.isatty()):
            return error("console", "needs a terminal (use deckhand bridge to run without one)")
        rc = runtime_config(args, config)
    except (ConfigError, RuntimeConfigError) as e:
        raise UsageError(str(e)) from None
    db = database_of(args, config)
    level = config.log_level
    return run_on_database(
        "console", db, lambda engine: _run(args, rc, engine, safe_url(engine), level)
    )
