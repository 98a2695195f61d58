"""``deckhand decode FILE``: a raw capture of link bytes to JSON lines, streaming."""

from __future__ import annotations

import argparse
import json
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


def _write(out: IO[str], messages: list[Message]) -> None:
    dumps = json.dumps
    out.write("".join(dumps(message_json(m)) + "\n" for m in messages))


def decode_stream(src: IO[bytes], out: IO[str]) -> Decoder:
    """Stream ``src`` through a Decoder, writing JSON lines; memory stays flat."""
    decoder = Decoder()
    while chunk := src.read(CHUNK):
        _write(out, decoder.feed(chunk))
    _write(out, decoder.finish())
    out.write(json.dumps({"summary": decoder.stats.as_dict()}) + "\n")
    return decoder


def run(args: argparse.Namespace) -> int:
    try:
        if args.file == "-":
            decode_stream(sys.stdin.buffer, sys.stdout)
        else:
            with open(args.file, "rb") as src:
                decode_stream(src, sys.stdout)
    except BrokenPipeError:
        return 0
    except OSError as exc:
        print(f"deckhand decode: error: cannot read {args.file}: {exc.strerror}", file=sys.stderr)
        return 1
    return 0
