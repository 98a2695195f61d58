"""``deckhand bridge``: headless guidance and the cargo mission, recorded as the daemon records.

    deckhand bridge --platform URL --vehicle URL [--mode guided|offboard|follow]
                    [--flavor ardupilot|px4] [--backend pymavlink|mavsdk]
                    [--signing-key FILE] [--vehicle-sysid N] [--fault-action hold|return|land]
                    [--db URL] [--config FILE] [--start] [--speedup N]

The station opens the platform link(s) and the vehicle link; the pilot flies the mission on
them (GUIDED set-points for ArduPilot, OFFBOARD for PX4; ``--mode`` picks the flavour's mode,
``--flavor`` the autopilot's rules, each implied by the other) with the newest survey saved
in the database, and everything (links, messages, the mission's states, alarms and operator
actions) is recorded into one session. ``--start`` starts the mission at once; otherwise the
pilot waits, streaming the GCS heartbeat, until SIGUSR1 starts it. SIGTERM and SIGINT stop the
run cleanly: with the helicopter airborne (or armed) the bridge first hands it to the
``--fault-action`` safe state (hold, return or land, ``[pilot] fault_action``) and waits, at
most 5 s, for the autopilot's COMMAND_ACK and its report of that mode, logging one line
(``hand-over: hold: the helicopter reports BRAKE``), then exits. The run also ends when the mission
has ended with the helicopter disarmed; the exit status is 0 unless the mission failed, the links
could not be opened, or the recording lost rows (shed from a full backlog, or unwritten at close:
one line says which). Nothing else ends it: an internal fault (anything that raises inside the
pilot, even its run ending) puts the helicopter in the ``--fault-action`` safe state with the
heartbeat going on, until a signal stops the bridge.

``--backend mavsdk`` (PX4 only) flies the same mission through MAVSDK, which opens the vehicle
URL itself; ``--mode follow`` flies the legs in the autopilot's own follow mode fed
FOLLOW_TARGET; ``--signing-key FILE`` signs the vehicle link (pymavlink only) and prints the
one-line reason when the vehicle refuses our signature. The bridge flies one vehicle: the
first autopilot heard on the vehicle link, or system ``--vehicle-sysid N``; any other system
changes nothing and raises one alarm. ``--speedup N`` (simulation only: refused with a serial
line other than a pseudo-terminal, or MAVSDK) runs the bridge's clock N times faster than real
time, to fly simulators run with the same ``--speedup N`` (ArduPilot's SITL, ``deckhand sim
platform``). See docs/guidance.md and docs/simulation.md.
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
    from bridge.mission import Record
    from bridge.pilot.pilot import Pilot
    from gcs.runtime.core import Runtime, RuntimeConfig

HELP = "headless guidance and cargo mission on real links, recorded as the daemon does"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_mission_arguments(p)
    p.add_argument("--start", action="store_true", help="start the mission at once")
    p.add_argument("--status-interval", type=float, default=5.0, metavar="S",
                   help="seconds between status lines (5)")  # fmt: skip
    p.add_argument("--log-format", choices=("kv", "json"), default="kv", help="log line format")
    p.add_argument("--speedup", type=float, default=1.0, metavar="N",
                   help="simulation only: run N times faster than real time, as the simulators "
                   "given the same --speedup N (1)")  # fmt: skip


async def _run(args: argparse.Namespace, rc: RuntimeConfig, engine: Engine) -> int:
    from bridge.links import LinkOpenError
    from gcs.commands.common import error
    from gcs.live_recording import log
    from gcs.runtime.core import build_runtime

    rt = build_runtime(rc, engine)
    try:
        await rt.start()
    except LinkOpenError as e:
        return error("bridge", str(e))
    try:
        pilot = rt.pilot
        assert pilot is not None  # the bridge's runtime always has one
        pilot.add_listener(lambda r: log.info("mission %s %s: %s", r.kind, r.name, r.detail))
        pilot.add_listener(_tell_operator)
        if pilot.survey is None:
            log.warning(
                "no survey saved in the database: the preflight waits for one "
                "(save one with deckhand survey --import FILE, or the console's survey screen)"
            )
        return await _fly(args, rt)
    finally:
        await rt.aclose()  # MAVSDK too, on every way out (a no-op once ``_fly`` closed it)


def _tell_operator(record: Record) -> None:
    """Signing trouble and offboard loss are printed as one line, beside the log."""
    if record.kind == "alarm" and record.name in ("signing", "offboard lost"):
        print(f"deckhand bridge: {record.name}: {record.detail}", file=sys.stderr, flush=True)


async def _fly(args: argparse.Namespace, rt: Runtime) -> int:
    """Fly until a signal or the mission's end on the ground; never leave it flying alone.
    Closes the runtime (MAVSDK included)."""
    from gcs.live_recording import log

    pilot = rt.pilot
    assert pilot is not None

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    loop.add_signal_handler(signal.SIGUSR1, pilot.start)
    rt.start_pilot()
    if args.start:
        pilot.start()
    await rt.run_until(lambda: _ended_on_the_ground(pilot), stop, keep_pilot_running=True)
    if stop.is_set():
        from gcs.runtime.headless import hand_over_if_flying

        await hand_over_if_flying(rt, "bridge", pilot.config.fault_action)
    snap = pilot.snapshot()
    await rt.aclose()
    source = "estimated" if snap.latency_estimated else "configured"
    log.info(
        "stopped phase=%s delivered=%d attempts=%d latency=%.3fs (%s)",
        snap.phase, snap.delivered, snap.attempts, snap.latency_s, source,
    )  # fmt: skip
    lost = rt.recording.loss_line() if rt.recording is not None else None
    if lost:
        from gcs.commands.common import error

        return error("bridge", lost)
    return 1 if snap.phase == "failed" else 0


def _ended_on_the_ground(pilot: Pilot) -> bool:
    """The mission is over and the helicopter disarmed: the bridge may stop on its own."""
    return bool(pilot.snapshot().finished and not pilot.mission.world.armed)


def runtime_config(args: argparse.Namespace, config: Config) -> RuntimeConfig:
    """The bridge's runtime: the links, one recording, the pilot."""
    from gcs.runtime.options import runtime_config as from_args

    return from_args(args, config, source="bridge", status_interval_s=args.status_interval)


def run(args: argparse.Namespace) -> int:
    from bridge.config import ConfigError, config_from_args
    from bridge.pilot.options import ChoiceError, pilot_choice
    from gcs.cli import UsageError
    from gcs.commands.common import database_of, run_on_database
    from gcs.logsetup import setup_logging
    from gcs.runtime.core import RuntimeConfigError
    from gcs.runtime.options import flavor_of

    try:
        pilot_choice(args, flavor_of(args))
    except (ChoiceError, RuntimeConfigError) as e:
        raise UsageError(str(e)) from None
    try:
        config = config_from_args(args)
        rc = runtime_config(args, config)
    except (ConfigError, RuntimeConfigError) as e:
        raise UsageError(str(e)) from None
    problem = speedup_problem(args.speedup, config, getattr(args, "backend", None))
    if problem:
        raise UsageError(problem)
    setup_logging(config.log_level, args.log_format)
    db = database_of(args, config)
    return run_on_database("bridge", db, lambda engine: _run(args, rc, engine), args.speedup)


def speedup_problem(speedup: float, config: Config, backend: str | None) -> str | None:
    """Why ``--speedup`` cannot be had (None if it can): a scaled clock is for simulators on
    network links (or pseudo-terminals) only; a serial line, a real radio, runs in real time,
    and so does MAVSDK."""
    from bridge.links import LinkUrlError, parse_link_url

    if not speedup > 0:
        return f"--speedup must be positive, got {speedup:g}"
    if speedup == 1.0:
        return None
    if backend == "mavsdk":
        return "--speedup is for simulation on the pymavlink backend: MAVSDK keeps real time"
    for link in config.links:
        try:
            serial = parse_link_url(link.url, link.baud).real_time
        except LinkUrlError:
            continue  # the runtime names a bad URL when it opens the links
        if serial:
            return f"--speedup is for simulation only: link {link.name} ({link.url}) is serial"
    return None
