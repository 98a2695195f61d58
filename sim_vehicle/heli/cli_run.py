"""``deckhand sim heli``: the options and the run, called by gcs/commands/sim.py."""

from __future__ import annotations

import argparse
import asyncio
import sys

from bridge.clock import run as run_on_clock
from bridge.links import LinkOpenError, LinkUrlError, parse_link_url
from sim_vehicle.heli.params import ParamError, Params, parse_assignment
from sim_vehicle.heli.runner import HeliRunner
from sim_vehicle.heli.signing import KeyError_, load_key, signing_timestamp_now
from sim_vehicle.heli.vehicle import SimVehicle


class HeliUsageError(ValueError):
    """A command line that cannot be run (the caller turns it into a UsageError)."""


def parse_home(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        lat, lon, alt = (float(x) for x in parts)
    except ValueError:
        raise HeliUsageError(f"--home must be LAT,LON,ALT, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise HeliUsageError(f"--home {text}: latitude or longitude out of range")
    return lat, lon, alt


def _speedup(text: str) -> float | None:
    if text.lower() == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        raise HeliUsageError(f"--speedup must be a number or max, got {text!r}") from None
    if not value > 0:
        raise HeliUsageError(f"--speedup must be positive, got {text}")
    return value


def build(args: argparse.Namespace) -> tuple[SimVehicle, list[str], float | None]:
    """The vehicle, its link URLs and the speed-up; HeliUsageError for a bad command line."""
    if not args.mavlink:
        raise HeliUsageError("give at least one --mavlink URL (e.g. udpout:127.0.0.1:14540)")
    for url in args.mavlink:
        try:
            parse_link_url(url)
        except LinkUrlError as exc:
            raise HeliUsageError(str(exc)) from None
    try:
        overrides = dict(parse_assignment(a) for a in args.param)
        if args.seed is not None:
            overrides["SIM_SEED"] = float(args.seed)
        Params(args.flavor, overrides)
        key = load_key(args.signing_key) if args.signing_key else None
    except (ParamError, KeyError_) as exc:
        raise HeliUsageError(str(exc)) from None
    vehicle = SimVehicle(args.flavor, parse_home(args.home), params=overrides, signing_key=key,
                         signing_timestamp=signing_timestamp_now())  # fmt: skip
    return vehicle, list(args.mavlink), _speedup(args.speedup)


async def _main(vehicle: SimVehicle, urls: list[str], duration_s: float | None) -> int:
    vehicle.boot_s = asyncio.get_running_loop().time()
    runner = HeliRunner(vehicle)
    try:
        await runner.open(urls)
    except (LinkOpenError, LinkUrlError) as exc:
        print(f"deckhand sim heli: error: {exc}", file=sys.stderr)
        return 1
    print(f"sim heli: {vehicle.flavor} helicopter on {', '.join(urls)}", file=sys.stderr)
    try:
        await runner.run(duration_s)
    finally:
        await runner.close()
    return 0


def execute(args: argparse.Namespace) -> int:
    """Run the simulator until Ctrl-C or --duration; HeliUsageError for a bad command line."""
    vehicle, urls, speedup = build(args)
    return run_on_clock(_main(vehicle, urls, args.duration), speedup=speedup)
