"""``deckhand sim ...``: the simulators, one sub-command each (``sim platform``; ``sim heli``).

``deckhand sim platform`` runs the simulated moving platform and sends its frames on links:

- every ``--out URL`` link (the helicopter's) carries TARGETS at 20 Hz;
- every ``--gs URL`` link (a ground station's) carries the same TARGETS and STATUS at 5 Hz,
  and takes SURVEY uploads, answered with an ACK on the same link.

Each link goes through the radio model (``--baud``, ``--ber``, ``--loss``, ``--latency``) in
both directions; a serial link with its own baud in the URL uses that baud instead.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from bridge.rig import FIX_LATENCY_S, PLATFORM_BAUD
from gcs.cli import UsageError

HELP = "run a simulator: the moving platform (sim platform) or the helicopter (sim heli)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="simulator", metavar="SIMULATOR", parser_class=type(p))
    _add_platform(sub)
    _add_heli(sub)


def run(args: argparse.Namespace) -> int:
    runner = getattr(args, "_sim_run", None)
    if runner is None:
        raise UsageError("name a simulator: platform or heli")
    return int(runner(args))


# --- sim platform ------------------------------------------------------------------------------

PLATFORM_HELP = "simulate the moving platform: car, GPS/INS and controller, frames on links"


def _add_platform(sub: Any) -> None:
    p = sub.add_parser("platform", help=PLATFORM_HELP, description=PLATFORM_HELP)
    p.add_argument(
        "--out",
        action="append",
        default=[],
        metavar="URL",
        help="helicopter link: TARGETS (repeatable)",
    )
    p.add_argument(
        "--gs",
        action="append",
        default=[],
        metavar="URL",
        help="ground-station link: TARGETS, STATUS, SURVEY/ACK (repeatable)",
    )
    p.add_argument(
        "--course",
        default="line",
        metavar="line|circle|figure8|FILE",
        help="course, or a CSV/JSON waypoint file (lat,lon or north,east columns)",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=2.0,
        metavar="M_S",
        help="speed in m/s (the original design: 1.5-2.0; default 2.0)",
    )
    p.add_argument(
        "--gps",
        default="rtk",
        choices=("rtk", "float", "dgps", "gps"),
        help="fix quality: RTK fixed, RTK float, DGPS, plain GPS (default rtk)",
    )
    p.add_argument(
        "--gps-latency",
        type=float,
        default=FIX_LATENCY_S,
        metavar="S",
        help=f"age of a fix when it is output (default {FIX_LATENCY_S:g} s, the bridge's "
        "default fix latency)",
    )
    p.add_argument(
        "--dropout",
        action="append",
        default=[],
        metavar="START:SECONDS",
        help="no GPS fix (no TARGETS) from START for SECONDS (repeatable)",
    )
    p.add_argument("--baud", type=int, default=PLATFORM_BAUD,
                   help=f"radio baud rate (default {PLATFORM_BAUD})")  # fmt: skip
    p.add_argument("--ber", type=float, default=0.0, help="bit error rate (default 0)")
    p.add_argument("--loss", type=float, default=0.0, help="whole-frame loss rate (default 0)")
    p.add_argument(
        "--latency",
        type=float,
        default=0.0,
        metavar="S",
        help="radio latency added to every frame (default 0)",
    )
    p.add_argument(
        "--speedup",
        default="1",
        metavar="N|max",
        help="run N times faster than real time, or max: as fast as the CPU allows",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (runs repeat; default 0)")
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="stop after S seconds of simulated time (default: run until Ctrl-C)",
    )
    p.add_argument(
        "--survey-script",
        type=float,
        default=None,
        metavar="SECONDS",
        help="stop, then set the antenna on the mount and on points 1-8, SECONDS each",
    )
    p.add_argument(
        "--survey-start",
        type=float,
        default=0.0,
        metavar="S",
        help="when the survey script starts (default 0: before the car drives off)",
    )
    p.add_argument(
        "--takeoff",
        default=None,
        metavar="LAT,LON",
        help="the helicopter's take-off point in STATUS (default: beside the course)",
    )
    p.add_argument(
        "--seq",
        default="link",
        choices=("link", "sender"),
        help="sequence numbers per link (default; the spec) or one counter for all",
    )
    p.set_defaults(_sim_run=run_platform, _prog=p.prog)


def _speedup(text: str) -> float | None:
    if text.lower() == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"--speedup must be a number or max, got {text!r}") from None
    if not value > 0:
        raise UsageError(f"--speedup must be positive, got {text}")
    return value


def _dropouts(items: list[str]) -> list[tuple[float, float]]:
    out = []
    for item in items:
        start, sep, length = item.partition(":")
        try:
            pair = (float(start), float(length))
        except ValueError:
            pair = (0.0, -1.0)
        if not sep or pair[0] < 0 or pair[1] <= 0:
            raise UsageError(f"--dropout must be START:SECONDS with SECONDS > 0, got {item!r}")
        out.append(pair)
    return out


def _latlon(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    lat, _, lon = text.partition(",")
    try:
        return float(lat), float(lon)
    except ValueError:
        raise UsageError(f"--takeoff must be LAT,LON in degrees, got {text!r}") from None


def run_platform(args: argparse.Namespace) -> int:
    from sim_vehicle.platform.cli_run import PlatformOptions, execute, prepare

    if not args.out and not args.gs:
        raise UsageError(
            "give at least one link: --out URL (helicopter) or --gs URL (ground station)"
        )
    if args.duration is not None and not args.duration > 0:
        raise UsageError(f"--duration must be positive, got {args.duration:g}")
    options = PlatformOptions(
        heli_urls=tuple(args.out),
        gs_urls=tuple(args.gs),
        course=args.course,
        speed_m_s=args.speed,
        gps=args.gps,
        gps_latency_s=args.gps_latency,
        dropouts=tuple(_dropouts(args.dropout)),
        baud=args.baud,
        ber=args.ber,
        loss=args.loss,
        latency_s=args.latency,
        speedup=_speedup(args.speedup),
        seed=args.seed,
        duration_s=args.duration,
        survey_dwell_s=args.survey_script,
        survey_start_s=args.survey_start,
        seq_scope=args.seq,
        takeoff_latlon=_latlon(args.takeoff),
    )
    try:
        setup = prepare(options)
    except ValueError as exc:  # a bad link URL, course file or parameter range
        raise UsageError(str(exc)) from None
    return execute(setup, sys.stderr)


# --- sim heli (sim_vehicle/heli/cli_run.py holds the options and the run) ---------------------


def _add_heli(sub: Any) -> None:
    from sim_vehicle.heli import cli_args

    p = sub.add_parser("heli", help=cli_args.HELP, description=cli_args.HELP)
    cli_args.add_arguments(p)
    p.set_defaults(_sim_run=run_heli, _prog=p.prog)


def run_heli(args: argparse.Namespace) -> int:
    from sim_vehicle.heli import cli_run

    try:
        return cli_run.execute(args)
    except cli_run.HeliUsageError as exc:
        raise UsageError(str(exc)) from None
