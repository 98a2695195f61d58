"""``deckhand decode``, run as a subprocess: JSON lines, stdin, errors, flat memory."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from protocol_strategies import forge

from protocol import Ack, Message, Status, Survey, Targets, encode

PTS = tuple((32.0355 + k * 1e-5, 118.8145 - k * 2e-5) for k in range(8))
TARGETS = Targets(PTS, 1.5, -0.25, 90.0)
STATUS = Status(32.0355, 118.8145, 12.5, 32.0361, 118.8139, 123456, 6, 17, 0.9, 3, 4)
STATUS_NO_HDOP = Status(32.0355, 118.8145, 12.5, 32.0361, 118.8139, 1, 1, 0, None, 0, 0)
SURVEY = Survey(4, tuple((6.0 + k * 0.5, -0.6 + k * 0.1) for k in range(8)))
ACK = Ack(3, 2, 0)
DECKHAND = shutil.which("deckhand") or "deckhand"


def deckhand(*args: str, stdin: bytes | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [DECKHAND, *args],
        input=None if stdin is None else stdin.decode("latin-1"),
        capture_output=True,
        text=True,
        encoding="latin-1",
        timeout=120,
    )


def capture() -> bytes:
    return b"".join(
        [
            b"\x00\x01noise",
            encode(TARGETS, 12),
            encode(STATUS, 13),
            b"\xeb\x90\x09",  # a bad header
            encode(SURVEY, 2),
            encode(ACK, 3)[:-1] + b"\x00",  # a CRC error
            encode(ACK, 3),
            encode(STATUS_NO_HDOP, 4),
            encode(ACK, 5)[:6],  # truncated at the end
        ]
    )


EXPECTED: list[dict[str, Any]] = [
    {
        "msg": "TARGETS",
        "seq": 12,
        "points": [list(p) for p in PTS],
        "v_north": 1.5,
        "v_east": -0.25,
        "heading": 90.0,
    },
    {
        "msg": "STATUS",
        "seq": 13,
        "antenna": [32.0355, 118.8145, 12.5],
        "takeoff": [32.0361, 118.8139],
        "gps_tow": 123456,
        "fix_type": 6,
        "satellites": 17,
        "hdop": 0.9,
        "flags": 3,
        "survey_id": 4,
    },
    {
        "msg": "SURVEY",
        "seq": 2,
        "survey_id": 4,
        "offsets": [[6.0 + k * 0.5, -0.6 + k * 0.1] for k in range(8)],
    },
    {"msg": "ACK", "seq": 3, "acked_msg_id": 3, "acked_seq": 2, "result": 0},
]


def check_output(stdout: str) -> None:
    lines = stdout.splitlines()
    got = [json.loads(line) for line in lines]
    assert len(got) == 6
    for want, line in zip(EXPECTED, got, strict=False):
        assert list(line) == list(want)  # the keys, in the order
        if want["msg"] == "SURVEY":
            for a, b in zip(line["offsets"], want["offsets"], strict=True):
                assert a == pytest.approx(b, abs=5e-4)
        elif want["msg"] == "TARGETS":
            for a, b in zip(line["points"], want["points"], strict=True):
                assert a == pytest.approx(b, abs=1e-7)
            assert {k: line[k] for k in ("seq", "v_north", "v_east", "heading")} == {
                k: want[k] for k in ("seq", "v_north", "v_east", "heading")
            }
        else:
            assert line == want
    assert got[4]["msg"] == "STATUS" and got[4]["hdop"] is None
    assert got[5] == {
        "summary": {
            "messages": {"TARGETS": 1, "STATUS": 2, "SURVEY": 1, "ACK": 1},
            "crc_errors": 1,
            "bad_headers": 1,
            "truncated": 1,
            "bytes_discarded": 7 + 3 + 11 + 6,
            "seq_gaps": 0 + 0 + 244 + 0 + 0,
            "invalid_values": 0,
            "invalid": {"TARGETS": 0, "STATUS": 0, "SURVEY": 0, "ACK": 0},
        }
    }
    assert lines[5].startswith('{"summary": {"messages": {"TARGETS": 1,')


def test_decode_a_file(tmp_path: Path) -> None:
    path = tmp_path / "link.bin"
    path.write_bytes(capture())
    run = deckhand("decode", str(path))
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""
    check_output(run.stdout)


def test_decode_stdin() -> None:
    run = deckhand("decode", "-", stdin=capture())
    assert run.returncode == 0, run.stderr
    check_output(run.stdout)


def test_empty_input() -> None:
    run = deckhand("decode", "-", stdin=b"")
    assert run.returncode == 0
    summary = json.loads(run.stdout)["summary"]
    assert summary["messages"] == {"TARGETS": 0, "STATUS": 0, "SURVEY": 0, "ACK": 0}


def test_refused_values_are_counted_not_printed() -> None:
    """A TARGETS with an infinite lat1 and a STATUS with a NaN altitude, CRCs valid."""
    import struct

    from protocol.codec import wire_size

    targets = bytearray(encode(TARGETS, 1)[5:-2])
    targets[0:8] = struct.pack("<d", float("inf"))
    status = bytearray(encode(STATUS, 2)[5:-2])
    status[16:20] = struct.pack("<f", float("nan"))
    data = forge(1, bytes(targets), 1) + encode(ACK, 2) + forge(2, bytes(status), 3)
    run = deckhand("decode", "-", stdin=data)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert len(lines) == 2 and json.loads(lines[0])["msg"] == "ACK"
    summary = json.loads(lines[1])["summary"]
    assert summary["invalid_values"] == 2
    assert summary["invalid"] == {"TARGETS": 1, "STATUS": 1, "SURVEY": 0, "ACK": 0}
    assert summary["messages"]["TARGETS"] == summary["messages"]["STATUS"] == 0
    assert summary["bytes_discarded"] == wire_size(1) + wire_size(2)
    assert summary["seq_gaps"] == 0  # refused, but received: no gap


def test_missing_file(tmp_path: Path) -> None:
    run = deckhand("decode", str(tmp_path / "nope.bin"))
    assert run.returncode == 1
    assert run.stdout == ""
    assert run.stderr.count("\n") == 1 and run.stderr.startswith("deckhand decode: error: ")
    assert "nope.bin" in run.stderr and "No such file" in run.stderr


def test_unreadable_file(tmp_path: Path) -> None:
    run = deckhand("decode", str(tmp_path))  # a directory
    assert run.returncode == 1 and run.stderr.count("\n") == 1


@pytest.mark.parametrize(
    "args", [["decode"], ["decode", "a", "b"], ["decode", "--frobnicate", "x"]]
)
def test_bad_arguments(args: list[str]) -> None:
    run = deckhand(*args)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "error:" in run.stderr


def test_closed_pipe_is_quiet(tmp_path: Path) -> None:
    path = tmp_path / "many.bin"
    path.write_bytes(encode(ACK, 1) * 200_000)
    proc = subprocess.Popen(
        [DECKHAND, "decode", str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 0
    assert err == b""


def peak_rss_kib(path: Path) -> int:
    """The decode command's peak resident memory, measured by a parent of its own."""
    probe = (
        "import resource, subprocess, sys\n"
        "subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, check=True)\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe, DECKHAND, "decode", str(path)],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    return int(out.stdout)


def write_capture(path: Path, megabytes: int) -> None:
    frames = encode(TARGETS, 1) + encode(STATUS, 2) + encode(ACK, 3) * 2
    noise = bytes(range(256)).replace(b"\xeb", b"\x00") * 4
    block = (frames + noise) * 64
    with path.open("wb") as f:
        for _ in range((megabytes << 20) // len(block)):
            f.write(block)


@pytest.mark.timeout(120)
def test_peak_memory_stays_flat(tmp_path: Path) -> None:
    small, large = tmp_path / "small.bin", tmp_path / "large.bin"
    write_capture(small, 8)
    write_capture(large, 80)
    rss_small, rss_large = peak_rss_kib(small), peak_rss_kib(large)
    # Loading the file whole (or keeping the messages) would add ~72 MiB or more.
    assert rss_large - rss_small < 12 * 1024, (rss_small, rss_large)


def test_a_large_hostile_capture_matches_decode_capture(tmp_path: Path) -> None:
    """Reads of 64 KiB take the Decoder's bulk path: the lines still match decode_capture."""
    import random

    from gcs.commands.decode import message_line
    from protocol.capture import decode_capture

    rnd = random.Random(8)
    pool: list[Message] = [TARGETS, STATUS, SURVEY, ACK]
    parts = []
    for k in range(6000):
        f = bytearray(encode(rnd.choice(pool), k & 0xFF))
        if rnd.random() < 0.1:
            f[rnd.randrange(len(f))] ^= 1 << rnd.randrange(8)
        elif rnd.random() < 0.05:
            f = f[: rnd.randrange(len(f))]
        parts.append(bytes(f) + rnd.randbytes(rnd.randrange(3)))
    data = b"".join(parts)
    path = tmp_path / "hostile.bin"
    path.write_bytes(data)
    run = deckhand("decode", str(path))
    assert run.returncode == 0, run.stderr
    messages, stats = decode_capture(data)
    want = [message_line(m) for m in messages]
    want.append(json.dumps({"summary": stats.as_dict()}))
    assert run.stdout.splitlines() == want
