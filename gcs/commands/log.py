"""``deckhand log``: the headless logging daemon. Records every link; never transmits.

    deckhand log --platform udp::14600 [--platform /dev/ttyUSB0:57600] [--vehicle udp::14550]
                 [--db URL] [--log-level info] [--config FILE]

Logs go to stderr as ``key=value`` lines (``--log-format json`` for JSON objects), with a
status line every ``--status-interval`` seconds (rates, loss, rows written and shed). SIGTERM
and SIGINT stop it: the links are closed, everything queued is written, the session is closed,
and it exits 0 when everything recorded was written; when rows were lost (shed from a full
backlog while the database could not keep up, refused, or unwritten at close) it says so in
one line and exits 1. ``--max-backlog-rows`` and ``--max-backlog-s`` bound what waits for the
database. Options win over the ``--config`` file.
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import signal
from typing import Any

from bridge.config import add_config_arguments, add_recorder_arguments

HELP = "headless logging daemon: record platform and vehicle links into the database"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config_arguments(p)
    add_recorder_arguments(p)
    p.add_argument(
        "--status-interval", type=float, metavar="S", help="seconds between status lines (5)"
    )
    p.add_argument(
        "--silence",
        type=float,
        metavar="S",
        help="a link quiet this long is logged as silent ([station] silence_s, default 2 s)",
    )
    p.add_argument("--log-format", choices=("kv", "json"), default="kv", help="log line format")
    p.add_argument("--notes", metavar="TEXT", help="notes stored with the session")


def _positive(args: argparse.Namespace) -> None:
    from gcs.cli import UsageError

    for name in ("status_interval", "silence"):
        value = getattr(args, name)
        if value is not None and value <= 0:
            raise UsageError(f"--{name.replace('_', '-')} must be positive, got {value:g}")


async def _daemon(args: argparse.Namespace, config: Any, engine: Any) -> int:
    from bridge.links import LinkOpenError
    from gcs.commands.common import error
    from gcs.live_recording import log, record

    loop = asyncio.get_running_loop()
    signalled, stop = asyncio.Event(), asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, signalled.set)
    station = config.make_station()
    sub = station.subscribe("recorder", maxsize=config.recorder.queue_size)
    try:
        await station.start()
    except LinkOpenError as e:
        return error("log", str(e))
    recorder = await _start_recorder(args, config, engine, station)
    # Everything imported so far lives as long as the daemon: keep the collector off it, or
    # each full collection walks SQLAlchemy's and pymavlink's hundreds of thousands of objects.
    gc.collect()
    gc.freeze()
    status_s = args.status_interval or config.station.status_interval_s
    log.info("started session=%d links=%s", recorder.session_id, _links_text(config))
    task = asyncio.create_task(
        record(station, recorder, stop, status_interval_s=status_s, subscription=sub)
    )
    await signalled.wait()
    log.info("stopping session=%d", recorder.session_id)
    await station.stop()  # first, so the links' last events are recorded too
    stop.set()
    rec = await task
    await recorder.close()
    log.info("stopped %s", rec.status_line(station).removeprefix("status "))
    lost = rec.loss_line()
    return error("log", lost) if lost else 0


async def _start_recorder(args: argparse.Namespace, config: Any, engine: Any, station: Any) -> Any:
    from gcs.recorder import Recorder

    recorder = Recorder(
        engine,
        config.links,
        source="log",
        notes=args.notes,
        commit_interval_s=config.recorder.commit_interval_s,
        record_raw=config.recorder.record_raw,
        max_backlog_rows=config.recorder.max_backlog_rows,
        max_backlog_s=config.recorder.max_backlog_s,
    )
    try:
        await recorder.start()
    except BaseException:
        await station.stop()
        raise
    return recorder


def _links_text(config: Any) -> str:
    return ",".join(f"{lk.name}={lk.url}" for lk in config.links)


def run(args: argparse.Namespace) -> int:
    from bridge.config import ConfigError, config_from_args
    from gcs.cli import UsageError
    from gcs.commands.common import run_on_database
    from gcs.logsetup import setup_logging

    _positive(args)
    try:
        config = config_from_args(args)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if not config.links:
        raise UsageError("nothing to record: give --platform URL and/or --vehicle URL")
    setup_logging(config.log_level, args.log_format)
    db = args.db or (config.database.url if args.config else None)
    return run_on_database("log", db, lambda engine: _daemon(args, config, engine))
