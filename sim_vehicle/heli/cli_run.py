"""``deckhand sim heli``: the options and the run, called by gcs/commands/sim.py."""

from __future__ import annotations

import argparse
import asyncio
import sys

from bridge.clock import run as run_on_clock
from bridge.links import Link, LinkOpenError, LinkUrlError, open_link, parse_link_url
from sim_vehicle.heli.params import ParamError, Params, parse_assignment
from sim_vehicle.heli.runner import HeliRunner
from sim_vehicle.heli.signing import KeyError_, load_key, signing_timestamp_now
from sim_vehicle.heli.targets_deck import TargetsDeck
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
    deck_from = getattr(args, "deck_from", None)
    for url in [*args.mavlink, *([deck_from] if deck_from else [])]:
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
    home = parse_home(args.home)
    deck = TargetsDeck(_loop_time, home[2]) if deck_from else None
    vehicle = SimVehicle(args.flavor, home, deck=deck, params=overrides, signing_key=key,
                         signing_timestamp=signing_timestamp_now())  # fmt: skip
    return vehicle, list(args.mavlink), _speedup(args.speedup)


def _loop_time() -> float:
    return asyncio.get_running_loop().time()


async def _main(
    vehicle: SimVehicle, urls: list[str], duration_s: float | None, deck_from: str | None
) -> int:
    vehicle.boot_s = asyncio.get_running_loop().time()
    runner = HeliRunner(vehicle)
    deck_link: Link | None = None
    try:
        await runner.open(urls)
        if deck_from and vehicle.cargo is not None:
            deck = vehicle.cargo.deck
            assert isinstance(deck, TargetsDeck)
            deck_link = await open_link(deck_from, name="deck", on_data=deck.on_data)
    except (LinkOpenError, LinkUrlError) as exc:
        print(f"deckhand sim heli: error: {exc}", file=sys.stderr)
        await runner.close()
        return 1
    deck_note = f", deck from {deck_from}" if deck_from else ""
    print(f"sim heli: {vehicle.flavor} helicopter on {', '.join(urls)}{deck_note}",
          file=sys.stderr)  # fmt: skip
    try:
        await runner.run(duration_s)
    finally:
        await runner.close()
        if deck_link is not None:
            await deck_link.close()
    return 0


def execute(args: argparse.Namespace) -> int:
    """Run the simulator until Ctrl-C or --duration; HeliUsageError for a bad command line."""
    vehicle, urls, speedup = build(args)
    deck_from = getattr(args, "deck_from", None)
    return run_on_clock(_main(vehicle, urls, args.duration, deck_from), speedup=speedup)
