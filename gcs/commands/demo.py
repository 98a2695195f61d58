"""``deckhand demo``: the whole system on one machine, in one process, on one event loop.

    deckhand demo [--headless] [--speedup N] [--duration S] [--report FILE] [--db URL]
                  [--flavor ardupilot|px4] [--seed N] [--backend pymavlink|mavsdk]
                  [--mode guided|offboard|follow]

The simulated platform drives its default course and the simulated helicopter (home at the
platform's take-off point) flies the cargo mission, each on a loopback UDP link to the station
runtime the bridge runs (``gcs.runtime``); the pilot runs the mission (started at once), the
recorder writes the session (source ``demo``) into the database every command uses (``--db``,
else ``$DECKHAND_DB``, else ``./deckhand.db``), and the console shows it all unless
``--headless`` (or when there is no terminal).
``--speedup N`` runs N times faster than real time; ``--speedup 0`` runs on the virtual clock,
as fast as the machine allows. The JSON report goes to stdout (and ``--report FILE``); the
exit status is 0 only when all four buckets were delivered. ``--mode follow`` flies the legs
in the simulated autopilot's own follow mode fed FOLLOW_TARGET; ``--backend mavsdk`` (px4)
flies through MAVSDK, which keeps real time, so it needs ``--speedup`` (1-4) rather than the
virtual clock.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs.commands.db import add_db_argument

if TYPE_CHECKING:
    from gcs.commands.common import StopSignals
    from gcs.demo.run import DemoRun
    from gcs.demo.system import DemoOptions

HELP = "the whole system on one machine: simulators, mission, recorder and console"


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
    p.add_argument("--mode", choices=("guided", "offboard", "follow"),
                   help="guided/offboard (set-points, the default) or follow")  # fmt: skip


def _check(args: argparse.Namespace) -> None:
    from gcs.cli import UsageError

    if args.speedup is not None and args.speedup < 0:
        raise UsageError(f"--speedup must be 0 (virtual clock) or positive, got {args.speedup:g}")
    if args.duration is not None and not args.duration > 0:
        raise UsageError(f"--duration must be positive, got {args.duration:g}")
    implied = {"guided": "ardupilot", "offboard": "px4"}.get(args.mode or "")
    if implied and implied != args.flavor:
        raise UsageError(f"--mode {args.mode} is not a mode of {args.flavor}")
    if args.backend == "mavsdk":
        if args.flavor != "px4" or args.mode == "follow":
            raise UsageError("--backend mavsdk flies --flavor px4 in offboard mode")
        if not args.speedup:
            raise UsageError("--backend mavsdk keeps real time: give --speedup N (1-4)")


def _db_url(args: argparse.Namespace) -> str:
    from gcs.storage.db import resolve_url

    return resolve_url(args.db)


def _headless(args: argparse.Namespace) -> bool:
    return bool(args.headless) or not (sys.stdin.isatty() and sys.stdout.isatty())


def _write_report(report: dict[str, Any], path: str | None) -> str | None:
    text = json.dumps(report, indent=2)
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
    from gcs.demo.system import DemoOptions

    return DemoOptions(
        flavor=args.flavor, seed=args.seed, silence_s=None if speedup == 0 else 2.0,
        backend=args.backend, control="follow" if args.mode == "follow" else "setpoints",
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
    problem = _write_report(report, args.report)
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
        return clock.run(run_demo(options, run_opts), speedup=speedup or None)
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
