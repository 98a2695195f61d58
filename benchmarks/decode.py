"""Decoding speed against pymavlink, in one run, on the same number of bytes.

    python benchmarks/decode.py            # 8 MB per stream, best of 5
    python benchmarks/decode.py --quick    # 1 MB, best of 1: a CI-size smoke run

The platform-link stream is TARGETS messages (the link's 20 Hz traffic, 57 bytes each) with
their points, velocity and heading changing; the peer is pymavlink's generated ardupilotmega
dialect, a fresh ``MAVLink`` object per run, ``parse_buffer`` on a stream of MAVLink 2
GLOBAL_POSITION_INT messages (40 bytes each) of the same byte count. Both are fed the same
pre-cut chunks of 4 KiB and of 64 bytes, and drop each batch of messages once counted, as a
link consumer would. The whole-capture decoder takes the stream at once, two ways: into
columns (``decode_capture_columns``: a numpy structured array per message type, every field
decoded; what replay and import use, and what the 20x target is set on), and into message
objects (``decode_capture``: the columns, then one list of all the objects). The Decoder is
also timed holding all of its messages to the end, as ``decode_capture`` must.
Rates are messages per CPU second (what the targets are set in) and megabytes per second.
Each is the best of several rounds that interleave the decoders; CPU time rather than wall
time, as the machine may be shared.
"""

from __future__ import annotations

import argparse
import gc
import math
import time
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol import Decoder, Targets, encode
from protocol.capture import count_capture, decode_capture, decode_capture_columns

T = TypeVar("T")
TARGETS = {"stream_4k": 3.0, "stream_64": 1.0, "columns": 20.0}


def link_stream(n_bytes: int) -> bytes:
    """TARGETS messages, moving along a straight course while turning, up to n_bytes."""
    out = bytearray()
    k = 0
    while len(out) < n_bytes:
        lat = 32.0355 + k * 1e-7
        lon = 118.8145 + k * 1.5e-7
        heading = (k * 0.37) % 360.0 - 180.0
        c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
        points = tuple(
            (lat + (6.0 * c - 0.6 * j * s) * 9e-6, lon + (6.0 * s + 0.6 * j * c) * 1.06e-5)
            for j in range(8)
        )
        out += encode(Targets(points, 1.8 * c, 1.8 * s, heading), k & 0xFF)
        k += 1
    return bytes(out[:n_bytes])


def mavlink_stream(n_bytes: int) -> bytes:
    """MAVLink 2 GLOBAL_POSITION_INT messages, up to n_bytes."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    out = bytearray()
    k = 0
    while len(out) < n_bytes:
        msg = mavlink.MAVLink_global_position_int_message(
            k * 50, 320355000 + k, 1188145000 + k, 12000, 3000, 150, -25, 3, 9000
        )
        out += msg.pack(mav)
        k += 1
    return bytes(out[:n_bytes])


def chunks(data: bytes, size: int) -> list[bytes]:
    return [data[i : i + size] for i in range(0, len(data), size)]


def run_pymavlink(parts: Sequence[bytes]) -> int:
    """Messages parsed; each batch is dropped once counted, as a link consumer would."""
    mav = mavlink.MAVLink(None)
    count = 0
    for part in parts:
        got = mav.parse_buffer(part)
        if got:
            count += len(got)
    return count


def run_stream(parts: Sequence[bytes]) -> int:
    """Messages decoded; each batch is dropped once counted, as a link consumer would."""
    decoder = Decoder()
    count = 0
    for part in parts:
        count += len(decoder.feed(part))
    return count + len(decoder.finish())


def run_stream_keep(parts: Sequence[bytes]) -> int:
    """Messages decoded, all held in one list to the end, as decode_capture returns them."""
    decoder = Decoder()
    kept: list[object] = []
    for part in parts:
        kept += decoder.feed(part)
    kept += decoder.finish()
    return len(kept)


def run_count(data: bytes) -> int:
    """Messages found and checked, counts made, no message values built."""
    return count_capture(data).total_messages


def run_columns(data: bytes) -> int:
    """Messages decoded into column tables, every field of every message; no objects."""
    return len(decode_capture_columns(data))


def run_capture(data: bytes) -> int:
    """Message objects; all of them are returned in one list, and held until counted."""
    return len(decode_capture(data)[0])


def timed(fn: Callable[[T], int], arg: T) -> tuple[int, float]:
    """Messages and CPU seconds of one run (CPU time: the machine may be shared and busy)."""
    gc.collect()
    t0 = time.process_time()
    count = fn(arg)
    return count, time.process_time() - t0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 MB, one repetition (for CI)")
    ap.add_argument("--megabytes", type=float, default=8.0, help="bytes per stream (default 8)")
    ap.add_argument("--repeat", type=int, default=5, help="best of this many runs (default 5)")
    args = ap.parse_args(argv)
    n_bytes = int((1.0 if args.quick else args.megabytes) * 1e6)
    repeat = 1 if args.quick else args.repeat
    link, mav = link_stream(n_bytes), mavlink_stream(n_bytes)
    runs: dict[str, tuple[Callable[[Any], int], object]] = {}
    for size, tag in ((4096, "4k"), (64, "64")):
        runs[f"pymavlink_{tag}"] = (run_pymavlink, chunks(mav, size))
        runs[f"stream_{tag}"] = (run_stream, chunks(link, size))
    runs["stream_keep"] = (run_stream_keep, chunks(link, 4096))
    runs["columns"] = (run_columns, link)
    runs["capture"] = (run_capture, link)
    runs["count"] = (run_count, link)
    run_capture(link[:100_000])  # load numpy before the clock starts
    rows: dict[str, tuple[int, float]] = {}
    for _ in range(repeat):  # rounds interleave the decoders, so a busy spell hits them all
        for key, (fn, arg) in runs.items():
            count, secs = timed(fn, arg)
            if key not in rows or secs < rows[key][1]:
                rows[key] = (count, secs)
    report(rows, n_bytes, repeat)
    return 0


def report(rows: dict[str, tuple[int, float]], n_bytes: int, repeat: int) -> None:
    print(f"{n_bytes / 1e6:.1f} MB per stream, best of {repeat}")
    print(f"{'decoder':<34}{'chunks':>8}{'messages':>11}{'seconds':>10}{'msg/s':>12}{'MB/s':>8}")
    labels = {
        "pymavlink_4k": ("pymavlink parse_buffer", "4 KiB"),
        "stream_4k": ("deckhand Decoder", "4 KiB"),
        "pymavlink_64": ("pymavlink parse_buffer", "64 B"),
        "stream_64": ("deckhand Decoder", "64 B"),
        "stream_keep": ("  ... keeping them all", "4 KiB"),
        "columns": ("deckhand decode_capture_columns", "whole"),
        "capture": ("deckhand decode_capture, objects", "whole"),
        "count": ("  ... counts, no values", "whole"),
    }
    for key, (name, chunk) in labels.items():
        count, secs = rows[key]
        rate_cell = f"{count / secs:>12,.0f}{n_bytes / secs / 1e6:>8.2f}"
        print(f"{name:<34}{chunk:>8}{count:>11}{secs:>10.3f}{rate_cell}")

    def rate(key: str) -> float:
        return rows[key][0] / rows[key][1]

    def speed(key: str) -> float:
        return 1.0 / rows[key][1]

    print(f"\n{'ratios (messages/s; bytes/s in brackets)':<60}target  result")
    for label, ours, peer, target in [
        ("Decoder / pymavlink, 4 KiB chunks", "stream_4k", "pymavlink_4k", TARGETS["stream_4k"]),
        ("Decoder / pymavlink, 64-byte chunks", "stream_64", "pymavlink_64", TARGETS["stream_64"]),
        (
            "columns: decode_capture_columns / pymavlink 4 KiB",
            "columns",
            "pymavlink_4k",
            TARGETS["columns"],
        ),
        ("objects: decode_capture / pymavlink 4 KiB", "capture", "pymavlink_4k", None),
        ("objects: decode_capture / Decoder, all kept", "capture", "stream_keep", None),
        ("counts only / pymavlink 4 KiB", "count", "pymavlink_4k", None),
    ]:
        r, b = rate(ours) / rate(peer), speed(ours) / speed(peer)
        verdict = "" if target is None else ("met" if r >= target else "NOT met")
        goal = "" if target is None else f">={target:g}x"
        print(f"  {label:<50}{r:>6.2f}x ({b:5.2f}x)  {goal:>7}  {verdict}")


if __name__ == "__main__":
    raise SystemExit(main())
