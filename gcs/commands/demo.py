"""``deckhand demo``: the whole system on one machine, in one process, on one event loop.

    deckhand demo [--headless] [--speedup N] [--duration S] [--report FILE] [--db URL]
                  [--flavor ardupilot|px4] [--seed N] [--backend pymavlink|mavsdk]
                  [--mode guided|offboard|follow]
                  [--course line|circle|figure8|FILE] [--speed M_S] [--gps rtk|float|dgps|gps]
                  [--radio-loss X] [--radio-ber X] [--radio-latency S] [--radio-jitter S]
                  [--radio-burst S] [--out URL ...] [--platform-sysid N] [--beacon-to-vehicle]

The simulated platform drives its course (``--course``, at ``--speed``, with ``--gps`` fix
quality) and the simulated helicopter (home at the
platform's take-off point) flies the cargo mission, each on a loopback UDP link to the station
runtime the bridge runs (``gcs.runtime``); the pilot runs the mission (started at once), the
recorder writes the session (source ``demo``) into the database every command uses (``--db``,
else ``$DECKHAND_DB``, else ``./deckhand.db``), and the console shows it all unless
``--headless`` (or when there is no terminal).
``--speedup N`` runs N times faster than real time; ``--speedup 0`` runs on the virtual clock,
as fast as the machine allows. The JSON report goes to the session in the database (a
``mission.report`` event), to ``--report FILE``, and headless to stdout; with the console,
which stays open on the mission's summary when the mission ends until the operator quits,
stdout gets no JSON, only one line on stderr. The exit status is 0 only when all four buckets
were delivered (or the operator quit the console before the mission ended). ``--mode follow``
flies the legs in the simulated autopilot's own follow mode fed FOLLOW_TARGET; ``--backend
mavsdk`` (px4) flies through MAVSDK, which keeps real time, so it needs ``--speedup`` (1-4)
rather than the virtual clock. The ``--radio-*`` options shape the platform link's radio:
frames lost, bits flipped, a constant latency, a further random jitter and batched delivery,
none of which the bridge's configuration is told of (it knows the baud only), as in the field.
``--out URL`` (repeatable, as the bridge's: ``bridge.router.endpoint``) shares the simulated
helicopter's traffic and the platform's beacon (``--platform-sysid``) with other ground
stations, so QGroundControl or MAVProxy can watch the demo; ``--beacon-to-vehicle`` sends the
beacon to the simulated helicopter too.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bridge.router.endpoint import add_out_arguments
from gcs.commands.db import add_db_argument

if TYPE_CHECKING:
    from gcs.commands.common import StopSignals
    from gcs.demo.run import DemoRun
    from gcs.demo.system import DemoOptions

HELP = "the whole system on one machine: simulators, mission, recorder and console"
#: The platform's numeric options: (option, default, metavar, low, high, unit, what it is).
#: The envelope the mission is meant for is 1.0-3.0 m/s, up to 5% loss and 150 ms latency;
#: the demo accepts a little more, and refuses what no platform link would do.
PLATFORM_OPTIONS = (
    ("--speed", 2.0, "M_S", 0.5, 4.0, " m/s", "the platform's speed"),
    ("--radio-loss", 0.0, "X", 0.0, 0.5, "", "fraction of platform-link frames lost"),
    ("--radio-ber", 0.0, "X", 0.0, 1e-2, "", "bit error rate of the platform link"),
    ("--radio-latency", 0.0, "S", 0.0, 1.0, " s",
     "constant platform-link delay the bridge is not told of"),
    ("--radio-jitter", 0.0, "S", 0.0, 1.0, " s",
     "a further random delay of 0..S on each frame, in order"),
    ("--radio-burst", 0.0, "S", 0.0, 2.0, " s", "frames held and delivered together every S s"),
)  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--headless", action="store_true", help="no console: print the report only")
    p.add_argument(
        "--speedup",
        type=float,
        default=None,
        metavar="N",
        help="N times faster than real time; 0: virtual clock, as fast as possible "
        "(default 1 with the console, 0 headless)",
    )
    p.add_argument(
        "--duration", type=float, metavar="S", help="end after S simulated seconds at the most"
    )
    p.add_argument("--report", metavar="FILE", help="also write the JSON report to FILE")
    add_db_argument(p)
    p.add_argument("--flavor", choices=("ardupilot", "px4"), default="ardupilot")
    p.add_argument("--seed", type=int, default=0, help="random seed of both simulators (0)")
    p.add_argument("--backend", choices=("pymavlink", "mavsdk"), default="pymavlink",
                   help="autopilot library (mavsdk: px4, needs --speedup N)")  # fmt: skip
    add_out_arguments(p)
    p.add_argument("--mode", choices=("guided", "offboard", "follow"),
                   help="guided/offboard (set-points, the default) or follow")  # fmt: skip
    _add_platform_arguments(p)


def _add_platform_arguments(p: argparse.ArgumentParser) -> None:
    """The platform's course, speed and GPS, and its radio link to the station."""
    p.add_argument(
        "--course",
        default="line",
        metavar="line|circle|figure8|FILE",
        help="the platform's course, or a CSV/JSON waypoint file (default line)",
    )
    p.add_argument(
        "--gps",
        choices=("rtk", "float", "dgps", "gps"),
        default="rtk",
        help="the platform's fix: RTK fixed, RTK float, DGPS, plain GPS (rtk)",
    )
    for option, default, metavar, low, high, unit, what in PLATFORM_OPTIONS:
        p.add_argument(
            option,
            type=float,
            default=default,
            metavar=metavar,
            help=f"{what}, {low:g}-{high:g}{unit} (default {default:g})",
        )


def _check_platform(args: argparse.Namespace) -> None:
    """The platform's options in their ranges and its course buildable (one line if not)."""
    import math

    from gcs.cli import UsageError
    from sim_vehicle.platform.courses import CourseError, build_course

    for option, _default, _metavar, low, high, unit, _what in PLATFORM_OPTIONS:
        value = getattr(args, option[2:].replace("-", "_"))
        if not (math.isfinite(value) and low <= value <= high):
            raise UsageError(f"{option} must be {low:g}-{high:g}{unit}, got {value:g}")
    try:
        build_course(args.course)
    except CourseError as e:
        raise UsageError(f"--course: {e}") from None


def _check(args: argparse.Namespace) -> None:
    from gcs.cli import UsageError

    if args.speedup is not None and args.speedup < 0:
        raise UsageError(f"--speedup must be 0 (virtual clock) or positive, got {args.speedup:g}")
    if args.duration is not None and not args.duration > 0:
        raise UsageError(f"--duration must be positive, got {args.duration:g}")
    implied = {"guided": "ardupilot", "offboard": "px4"}.get(args.mode or "")
    if implied and implied != args.flavor:
        raise UsageError(f"--mode {args.mode} is not a mode of {args.flavor}")
    if args.backend == "mavsdk" and (args.out or args.beacon_to_vehicle):
        raise UsageError("--out and --beacon-to-vehicle need the pymavlink backend")
    if args.backend == "mavsdk":
        if args.flavor != "px4" or args.mode == "follow":
            raise UsageError("--backend mavsdk flies --flavor px4 in offboard mode")
        if not args.speedup:
            raise UsageError("--backend mavsdk keeps real time: give --speedup N (1-4)")
    _check_platform(args)
    _check_out(args)


def _check_out(args: argparse.Namespace) -> None:
    """The endpoints' URLs and the platform's system id (one line if not)."""
    from bridge.router.endpoint import EndpointError, OutConfig, endpoints_of, platform_sysid_of
    from gcs.cli import UsageError

    try:
        endpoints_of(tuple(OutConfig(url) for url in args.out or ()))
        platform_sysid_of(args)
    except EndpointError as e:
        raise UsageError(str(e)) from None


def _db_url(args: argparse.Namespace) -> str:
    from gcs.storage.db import resolve_url

    return resolve_url(args.db)


def _headless(args: argparse.Namespace) -> bool:
    return bool(args.headless) or not (sys.stdin.isatty() and sys.stdout.isatty())


def _write_report(report: dict[str, Any], path: str | None, console: bool) -> str | None:
    """The report to stdout (headless) or in one line to stderr (the console showed its
    summary), and to ``path``; what went wrong writing it, or None."""
    text = json.dumps(report, indent=2)
    if console:
        where = f"; the report is in {path}" if path else ""
        print(f"deckhand demo: {report['buckets_delivered']}/4 buckets delivered in "
              f"{report['mission_time_s']:.1f} s, ended: {report['ended']}{where}",
              file=sys.stderr, flush=True)  # fmt: skip
    else:
        print(text)
    if path is None:
        return None
    try:
        Path(path).write_text(text + "\n", encoding="utf-8")
    except OSError as exc:
        return f"cannot write the report to {path}: {exc.strerror}"
    return None


def demo_options(args: argparse.Namespace, speedup: float) -> DemoOptions:
    """The demo's options (what its runtime is built from) from the command line."""
    from bridge.rig import PLATFORM_BAUD
    from bridge.router.endpoint import platform_sysid_of
    from gcs.demo.system import DemoOptions
    from sim_vehicle.radio import RadioConfig

    radio = RadioConfig(
        baud=PLATFORM_BAUD, loss=args.radio_loss, ber=args.radio_ber,
        latency_s=args.radio_latency, jitter_s=args.radio_jitter, burst_s=args.radio_burst,
    )  # fmt: skip
    return DemoOptions(
        flavor=args.flavor, seed=args.seed, silence_s=None if speedup == 0 else 2.0,
        backend=args.backend, control="follow" if args.mode == "follow" else "setpoints",
        course=args.course, speed_m_s=args.speed, gps=args.gps, radio=radio,
        out=tuple(args.out or ()), platform_sysid=platform_sysid_of(args),
        beacon_to_vehicle=bool(args.beacon_to_vehicle),
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from gcs.commands.common import StopSignals, error
    from gcs.demo.run import DemoRun
    from gcs.storage.db import StorageError, open_database

    _check(args)
    headless = _headless(args)
    if not args.headless and headless:
        print("deckhand demo: no terminal: running headless", file=sys.stderr)
    speedup = args.speedup if args.speedup is not None else (0.0 if headless else 1.0)
    db_url = _db_url(args)
    try:
        engine = open_database(db_url)
    except StorageError as e:
        return error("demo", str(e))
    print(f"deckhand demo: recording into {db_url}", file=sys.stderr, flush=True)
    console = None
    if not headless:
        from gcs.demo.console import run_console

        console = run_console
    with StopSignals() as stop:
        run_opts = DemoRun(
            duration_s=args.duration, engine=engine, db_url=db_url, console=console,
            until=lambda _ctx: stop.received is not None,
        )  # fmt: skip
        report = _fly(demo_options(args, speedup), run_opts, speedup)
    if isinstance(report, int):
        return report
    if stop.received is not None:
        report["ended"] = stop.received.name
    problem = _write_report(report, args.report, console is not None)
    if problem is not None:
        return error("demo", problem)
    return _status(report, stop)


def _fly(options: DemoOptions, run_opts: DemoRun, speedup: float) -> dict[str, Any] | int:
    """The report of the run, or the exit status of its failure (one line said)."""
    from sqlalchemy import exc

    from bridge import clock
    from gcs.commands.common import error
    from gcs.demo.run import ConsoleFailed, run_demo
    from gcs.storage.db import StorageError, describe_error

    try:
        return clock.run(run_demo(options, run_opts), speedup=speedup or None, elastic=True)
    except KeyboardInterrupt:
        return 130
    except ConsoleFailed as e:
        return error("demo", str(e))
    except StorageError as e:
        return error("demo", str(e))
    except exc.SQLAlchemyError as e:
        return error("demo", f"database: {describe_error(e)}")
    except OSError as e:
        return error("demo", str(e))
    finally:
        run_opts.engine.dispose()


def _status(report: dict[str, Any], stop: StopSignals) -> int:
    """0 when all four buckets were delivered or the operator quit the console; 128 + N after
    signal N (the report written all the same); else 1."""
    if stop.received is not None:
        return stop.status
    return 0 if report["buckets_delivered"] == 4 or report["ended"] == "console" else 1
