"""``deckhand decode FILE``: a raw capture of link bytes to JSON lines, streaming."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import IO, Any

from protocol import Ack, Decoder, Message, Status, Survey, Targets

HELP = "decode a raw platform-link capture (FILE or - for stdin) to JSON lines"
CHUNK = 1 << 16


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="capture of raw link bytes, or - for stdin")


def message_json(m: Message) -> dict[str, Any]:
    """The JSON form of a message, as ``deckhand decode`` prints it."""
    if isinstance(m, Targets):
        return {
            "msg": "TARGETS",
            "seq": m.seq,
            "points": [list(p) for p in m.points],
            "v_north": m.v_north_m_s,
            "v_east": m.v_east_m_s,
            "heading": m.heading_deg,
        }
    if isinstance(m, Status):
        return {
            "msg": "STATUS",
            "seq": m.seq,
            "antenna": [m.antenna_lat_deg, m.antenna_lon_deg, m.antenna_alt_m],
            "takeoff": [m.takeoff_lat_deg, m.takeoff_lon_deg],
            "gps_tow": m.gps_tow_ms,
            "fix_type": m.fix_type,
            "satellites": m.satellites,
            "hdop": m.hdop,
            "flags": m.flags,
            "survey_id": m.survey_id,
        }
    if isinstance(m, Survey):
        return {
            "msg": "SURVEY",
            "seq": m.seq,
            "survey_id": m.survey_id,
            "offsets": [list(o) for o in m.offsets],
        }
    assert isinstance(m, Ack)
    return {
        "msg": "ACK",
        "seq": m.seq,
        "acked_msg_id": m.acked_msg_id,
        "acked_seq": m.acked_seq,
        "result": m.result,
    }


def _finite_or_null(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, list | tuple):
        return [_finite_or_null(v) for v in value]
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    return value


def message_line(m: Message) -> str:
    """One JSON line; a NaN or infinity (the receiver refuses them; a guard) becomes null."""
    obj = message_json(m)
    try:
        return json.dumps(obj, allow_nan=False)
    except ValueError:
        return json.dumps(_finite_or_null(obj), allow_nan=False)


def _write(out: IO[str], messages: list[Message]) -> None:
    if messages:
        out.write("".join([message_line(m) + "\n" for m in messages]))


def decode_stream(src: IO[bytes], out: IO[str]) -> Decoder:
    """Stream ``src`` through a Decoder, writing JSON lines; memory stays flat."""
    decoder = Decoder()
    while chunk := src.read(CHUNK):
        _write(out, decoder.feed(chunk))
    _write(out, decoder.finish())
    out.write(json.dumps({"summary": decoder.stats.as_dict()}) + "\n")
    return decoder


def _open(path: str) -> IO[bytes]:
    return sys.stdin.buffer if path == "-" else open(path, "rb")


def run(args: argparse.Namespace) -> int:
    try:
        src = _open(args.file)
    except OSError as exc:
        print(f"deckhand decode: error: cannot open {args.file}: {exc.strerror}", file=sys.stderr)
        return 1
    try:
        with src:
            decode_stream(src, sys.stdout)
    except BrokenPipeError:
        # The reader went away (| head): stop quietly, and keep the interpreter's own final
        # flush from complaining about the pipe as well.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:
        print(f"deckhand decode: error: {args.file}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    return 0
