"""``deckhand log``: the headless logging daemon. Records every link; never transmits.

    deckhand log --platform udp::14600 [--platform /dev/ttyUSB0:57600] [--vehicle udp::14550]
                 [--out URL ...] [--db URL] [--log-level info] [--config FILE]

With ``--out URL`` (``bridge.router``) other ground stations share the vehicle link: they get
its traffic and what they send reaches the vehicle (the daemon transmits that, and only that).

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
from typing import TYPE_CHECKING

from bridge.config import add_config_arguments, add_recorder_arguments
from bridge.router.endpoint import add_out_arguments

if TYPE_CHECKING:
    from sqlalchemy import Engine

    from bridge.config import Config
    from gcs.runtime.core import RuntimeConfig

HELP = "headless logging daemon: record platform and vehicle links into the database"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config_arguments(p)
    add_recorder_arguments(p)
    add_out_arguments(p)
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


def runtime_config(args: argparse.Namespace, config: Config) -> RuntimeConfig:
    """The daemon's runtime: every configured link recorded, no pilot."""
    from gcs.runtime.core import RecordingSettings, RuntimeConfig

    recording = RecordingSettings(
        "log", config.recorder, notes=args.notes,
        status_interval_s=args.status_interval or config.station.status_interval_s,
    )  # fmt: skip
    from bridge.router.endpoint import EndpointError, platform_sysid_of
    from gcs.cli import UsageError

    try:
        sysid = platform_sysid_of(args)
    except EndpointError as e:
        raise UsageError(str(e)) from None
    return RuntimeConfig(
        links=config.links, station=config.station, recording=recording,
        endpoints=config.endpoints(), platform_sysid=sysid,
        beacon_to_vehicle=config.router.beacon_to_vehicle,
    )  # fmt: skip


async def _daemon(args: argparse.Namespace, rc: RuntimeConfig, engine: Engine) -> int:
    from bridge.links import LinkOpenError
    from gcs.commands.common import error
    from gcs.live_recording import log
    from gcs.runtime.core import build_runtime

    loop = asyncio.get_running_loop()
    signalled = asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, signalled.set)
    rt = build_runtime(rc, engine)
    recording = rt.recording
    assert recording is not None  # the daemon's runtime is its recording
    try:
        await rt.start()
    except LinkOpenError as e:
        return error("log", str(e))
    try:
        # Everything imported so far lives as long as the daemon: keep the collector off it,
        # or each full collection walks SQLAlchemy's and pymavlink's hundreds of thousands of
        # objects.
        gc.collect()
        gc.freeze()
        session = recording.recorder.session_id
        log.info("started session=%d links=%s", session, _links_text(rc))
        await signalled.wait()
        log.info("stopping session=%d", session)
    finally:
        await rt.aclose()  # the station first, so the links' last events are recorded too
    if recording.result is not None:
        log.info("stopped %s", recording.result.status_line(rt.station).removeprefix("status "))
    lost = recording.loss_line()
    return error("log", lost) if lost else 0


def _links_text(rc: RuntimeConfig) -> str:
    return ",".join(f"{lk.name}={lk.url}" for lk in rc.links)


def run(args: argparse.Namespace) -> int:
    from bridge.config import ConfigError, config_from_args
    from gcs.cli import UsageError
    from gcs.commands.common import database_of, run_on_database
    from gcs.logsetup import setup_logging

    _positive(args)
    try:
        config = config_from_args(args)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if not config.links:
        raise UsageError("nothing to record: give --platform URL and/or --vehicle URL")
    if (config.out or config.router.beacon_to_vehicle) and not any(
        lk.role == "vehicle" for lk in config.links
    ):
        what = "--out" if config.out else "--beacon-to-vehicle"
        raise UsageError(f"{what} needs the vehicle link: give --vehicle URL")
    setup_logging(config.log_level, args.log_format)
    db = database_of(args, config)
    rc = runtime_config(args, config)
    return run_on_database("log", db, lambda engine: _daemon(args, rc, engine))
