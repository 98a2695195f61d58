"""``deckhand sim platform`` as an operator runs it: real processes, sockets, a pty."""

from __future__ import annotations

import contextlib
import os
import select
import signal
import socket
import subprocess
import sys
import time
import tty
from collections.abc import Callable
from typing import Any

import pytest

from protocol import Decoder, Survey, encode
from protocol.messages import Ack
from sim_vehicle.platform.geometry import PlatformGeometry

# Not ``-m gcs.cli``: that runs the module as __main__, whose UsageError is another class.
DECKHAND = [sys.executable, "-c", "import sys; from gcs.cli import main; sys.exit(main())"]
Decoded = list[dict[str, Any]]


def _udp() -> tuple[socket.socket, int]:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    return s, s.getsockname()[1]


def _collect(
    proc: subprocess.Popen[bytes], fds: dict[int, Callable[[], bytes]]
) -> dict[int, bytes]:
    """Read every source until the process has ended and nothing more comes."""
    got = {fd: bytearray() for fd in fds}
    deadline = time.monotonic() + 60.0
    quiet_since: float | None = None
    while time.monotonic() < deadline:
        ready, _, _ = select.select(list(fds), [], [], 0.05)
        for fd in ready:
            with contextlib.suppress(OSError):
                got[fd] += fds[fd]()
        if proc.poll() is not None:
            if ready:
                quiet_since = None
            elif quiet_since is None:
                quiet_since = time.monotonic()
            elif time.monotonic() - quiet_since > 0.3:
                break
    return {fd: bytes(b) for fd, b in got.items()}


def _counts(decoded: Decoded) -> dict[str, int]:
    return dict(decoded[-1]["summary"]["messages"])


def test_udp_links_carry_targets_and_status_to_the_right_places(
    decode_cli: Callable[[bytes], Decoded], shape_errors: Callable[..., list[float]]
) -> None:
    heli, heli_port = _udp()
    gs, gs_port = _udp()
    proc = subprocess.Popen(
        [
            *DECKHAND,
            "sim",
            "platform",
            "--out",
            f"udpout:127.0.0.1:{heli_port}",
            "--gs",
            f"udpout:127.0.0.1:{gs_port}",
            "--speedup",
            "max",
            "--duration",
            "5",
            "--takeoff",
            "32.0357,118.8144",
        ],
        stderr=subprocess.PIPE,
    )
    fh, fg = heli.fileno(), gs.fileno()
    got = _collect(proc, {fh: lambda: heli.recv(65536), fg: lambda: gs.recv(65536)})
    _, err = proc.communicate(timeout=30)
    heli.close()
    gs.close()
    assert proc.returncode == 0, err.decode()
    lines = err.decode().splitlines()
    assert lines[0].startswith("deckhand sim platform: line course at 2 m/s, rtk GPS")
    to_heli = decode_cli(got[fh])
    to_gs = decode_cli(got[fg])
    assert _counts(to_heli) == {"TARGETS": 100, "STATUS": 0, "SURVEY": 0, "ACK": 0}
    assert _counts(to_gs) == {"TARGETS": 100, "STATUS": 25, "SURVEY": 0, "ACK": 0}
    takeoffs = {tuple(m["takeoff"]) for m in to_gs if m.get("msg") == "STATUS"}
    assert takeoffs == {(32.0357, 118.8144)}
    for decoded in (to_heli, to_gs):
        targets = [m for m in decoded if m.get("msg") == "TARGETS"]
        assert max(shape_errors(targets, PlatformGeometry())) < 0.02
        assert decoded[-1]["summary"]["seq_gaps"] == 0


def test_a_pty_works_as_a_serial_line_both_ways() -> None:
    master, slave = os.openpty()
    tty.setraw(master)
    os.set_blocking(master, False)
    device = os.ttyname(slave)
    proc = subprocess.Popen(
        [
            *DECKHAND,
            "sim",
            "platform",
            "--gs",
            f"serial:{device}:57600",
            "--speedup",
            "20",
            "--duration",
            "10",
        ],
        stderr=subprocess.PIPE,
    )
    received = bytearray()
    sent = False
    offsets = tuple((f + 0.1, r) for f, r in PlatformGeometry().survey_offsets())
    deadline = time.monotonic() + 60.0
    while proc.poll() is None and time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.05)
        if ready:
            try:
                received += os.read(master, 65536)
            except OSError:
                break
        if received and not sent:
            os.write(master, encode(Survey(77, offsets), seq=9))
            sent = True
    _, err = proc.communicate(timeout=30)
    os.close(master)
    os.close(slave)
    assert proc.returncode == 0, err.decode()
    d = Decoder()
    msgs = d.feed(bytes(received))
    acks = [m for m in msgs if isinstance(m, Ack)]
    assert [(a.acked_msg_id, a.acked_seq, a.result) for a in acks] == [(3, 9, 0)]
    assert d.stats.messages["TARGETS"] > 150 and d.stats.messages["STATUS"] > 35
    assert d.stats.crc_errors == d.stats.seq_gaps == 0


def test_survey_script_shows_in_status(decode_cli: Callable[[bytes], Decoded]) -> None:
    gs, port = _udp()
    proc = subprocess.Popen(
        [
            *DECKHAND,
            "sim",
            "platform",
            "--gs",
            f"udpout:127.0.0.1:{port}",
            "--speedup",
            "max",
            "--duration",
            "8",
            "--survey-script",
            "0.5",
        ],
        stderr=subprocess.PIPE,
    )
    fg = gs.fileno()
    got = _collect(proc, {fg: lambda: gs.recv(65536)})
    proc.communicate(timeout=30)
    gs.close()
    decoded = decode_cli(got[fg])
    statuses = [m for m in decoded if m.get("msg") == "STATUS"]
    in_survey = [s for s in statuses if s["flags"] & 0x04]
    assert 15 <= len(in_survey) <= 25  # 8 points x 0.5 s at 5 Hz
    assert all(not s["flags"] & 0x08 for s in in_survey)  # motion disabled
    assert len({(round(s["antenna"][0], 6), round(s["antenna"][1], 6)) for s in in_survey}) >= 8
    assert statuses[-1]["flags"] & 0x08 and not statuses[-1]["flags"] & 0x04
    # 160 fixes in 8 s, none sent while the antenna was off its mount (4 s).
    assert _counts(decoded)["TARGETS"] == 80


@pytest.mark.parametrize(
    ("args", "why"),
    [
        ([], "give at least one link"),
        (["--out", "bogus:1"], "bad link URL"),
        (["--out", "udpout:127.0.0.1:9", "--course", "/no/such.csv"], "cannot read course file"),
        (["--out", "udpout:127.0.0.1:9", "--speedup", "fast"], "--speedup must be a number"),
        (["--out", "udpout:127.0.0.1:9", "--dropout", "3"], "--dropout must be START:SECONDS"),
        (["--out", "udpout:127.0.0.1:9", "--ber", "0.7"], "bit error rate"),
        (["--out", "udpout:127.0.0.1:9", "--speed", "0"], "speed must be in"),
        (["--out", "udpout:127.0.0.1:9", "--gps", "glonass"], "invalid choice"),
        (["--out", "udpout:127.0.0.1:9", "--takeoff", "north"], "--takeoff must be LAT,LON"),
        (["--out", "udpout:127.0.0.1:9", "--takeoff", "0,0"], "m from the course"),
    ],
)
def test_misuse_is_a_one_line_error_with_status_2(args: list[str], why: str) -> None:
    proc = subprocess.run(
        [*DECKHAND, "sim", "platform", *args], capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 2
    assert why in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr


def test_a_link_that_cannot_open_is_a_runtime_error() -> None:
    proc = subprocess.run(
        [*DECKHAND, "sim", "platform", "--out", "serial:/dev/no-such-tty:57600", "--duration", "1"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 1
    assert proc.stderr.startswith("deckhand sim platform: error:")
    assert "Traceback" not in proc.stderr


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_tcp_server_link_serves_a_ground_station_and_ctrl_c_ends_cleanly() -> None:
    port = _free_port()
    proc = subprocess.Popen(
        [*DECKHAND, "sim", "platform", "--gs", f"tcpin:127.0.0.1:{port}", "--speedup", "5"],
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 30.0
    client = None
    while client is None and time.monotonic() < deadline:
        try:
            client = socket.create_connection(("127.0.0.1", port), timeout=1.0)
        except OSError:
            time.sleep(0.05)
    assert client is not None, "the platform's TCP server never came up"
    d = Decoder()
    acks: list[Ack] = []
    client.settimeout(0.2)
    sent = False
    while not acks and time.monotonic() < deadline:
        with contextlib.suppress(TimeoutError):
            acks += [m for m in d.feed(client.recv(65536)) if isinstance(m, Ack)]
        if d.stats.messages["STATUS"] and not sent:
            client.sendall(encode(Survey(3, PlatformGeometry().survey_offsets()), seq=1))
            sent = True
    client.close()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert [(a.acked_seq, a.result) for a in acks] == [(1, 0)]
    assert d.stats.messages["TARGETS"] > 0 and d.stats.crc_errors == 0
    assert proc.returncode == 130
    text = err.decode()
    assert "Traceback" not in text
    assert "s simulated" in text and "frames sent" in text
