"""Databases that cannot be trusted or written: a damaged file is refused by every command and
left as it was; a read-only one is read by sessions, export and replay, and nothing is written.
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import shutil
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import gcs_test_data as data
import pytest
from daemon_helpers import free_udp_port

from bridge.clock import run
from bridge.station.link_spec import LinkSpec
from gcs.recorder import Recorder
from gcs.storage.db import open_database
from protocol import Decoder, encode

N = 2000
N_READ = 300
PAGE = 4096


def record(path: Path, n: int = N) -> None:
    """A real session: platform frames (raw and decoded) and the helicopter's MAVLink bytes."""
    engine = open_database(str(path))
    links = [LinkSpec("p0", "udp::14600", "platform"), LinkSpec("heli", "udp::14550", "vehicle")]
    mav = data.mav()

    async def go() -> None:
        async with Recorder(engine, links) as rec:
            for k in range(n):
                t = 1.8e9 + k * 0.05
                m = data.targets(k)
                rec.raw("p0", t, encode(m, k % 256))
                rec.platform("p0", t, m)
                rec.raw("heli", t, data.mav_bytes(mav, k))

    run(go(), speedup=None)
    engine.dispose()


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file in ``folder``: its bytes and modification time."""
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


def deckhand(*args: str, wrap: Callable[[list[str]], list[str]] = list) -> subprocess.Popen[str]:
    cmd = wrap([sys.executable, "-m", "gcs.cli", *args])
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def damage(path: Path) -> None:
    """Garbage over two pages inside the file, as a failing disk or a bad copy leaves it."""
    pages = path.stat().st_size // PAGE
    rnd = random.Random(11)
    with path.open("r+b") as f:
        for page in (pages // 3, pages // 2):
            f.seek(page * PAGE)
            f.write(rnd.randbytes(PAGE))


def test_a_damaged_database_is_refused_by_every_command_and_left_as_it_was(
    tmp_path: Path,
) -> None:
    folder = tmp_path / "station"
    folder.mkdir()
    db = folder / "deckhand.db"
    record(db)
    damage(db)
    before = snapshot(folder)
    assert list(before) == ["deckhand.db"]
    out = tmp_path / "out.csv"
    cases = {
        "log": deckhand("log", "--platform", f"udp:127.0.0.1:{free_udp_port()}", "--db", str(db)),
        "sessions": deckhand("sessions", "--db", str(db)),
        "export": deckhand(
            "export", "--db", str(db), "--session", "1", "--format", "csv", "--out", str(out)
        ),
        "replay": deckhand(
            "replay", "--db", str(db), "--session", "1", "--out", "udpout:127.0.0.1:9"
        ),
        "db upgrade": deckhand("db", "upgrade", "--db", str(db)),
    }
    try:
        for name, proc in cases.items():
            _, err = proc.communicate(timeout=60)
            lines = err.strip().splitlines()
            assert proc.returncode == 1, f"{name}: exit {proc.returncode}: {err}"
            assert len(lines) == 1 and "Traceback" not in err, f"{name}: {err}"
            assert lines[0].startswith(f"deckhand {name.split()[0]}: error: database "), lines[0]
            assert "is damaged (PRAGMA quick_check: " in lines[0], lines[0]
    finally:
        for proc in cases.values():
            with contextlib.suppress(ProcessLookupError):
                proc.kill()
    assert snapshot(folder) == before  # no session, no -wal or -shm, not a byte changed
    assert not out.exists()


@dataclass
class ReadOnly:
    """A database the commands may read and not write, and how to run them to see it so."""

    db: str  # what --db gets
    folder: Path  # where the file really is (to prove nothing changed)
    wrap: Callable[[list[str]], list[str]] = list
    undo: list[list[str]] = field(default_factory=list)


def _usb_stick(tmp_path: Path, folder: Path) -> ReadOnly:
    """The folder mounted read-only (a USB stick copied at the station), in a mount namespace
    of each command's own, so nothing outside the test ever sees the mount."""
    mnt = tmp_path / "stick"
    mnt.mkdir()
    script = 'mount --bind -o ro "$1" "$2" && shift 2 && exec "$@"'

    def wrap(cmd: list[str]) -> list[str]:
        return ["unshare", "-m", "sh", "-c", script, "sh", str(folder), str(mnt), *cmd]

    probe = subprocess.run(wrap(["sh", "-c", f"! touch {mnt}/probe"]), capture_output=True)
    if probe.returncode != 0 or not shutil.which("unshare"):
        pytest.skip("cannot mount a folder read-only here (needs unshare and mount rights)")
    return ReadOnly(str(mnt / "deckhand.db"), folder, wrap)


def _immutable(folder: Path) -> ReadOnly:
    path = folder / "deckhand.db"
    if not shutil.which("chattr") or subprocess.run(["chattr", "+i", str(path)]).returncode:
        pytest.skip("chattr +i does not work here")
    return ReadOnly(str(path), folder, undo=[["chattr", "-i", str(path)]])


def _no_permission(folder: Path) -> ReadOnly:
    if os.geteuid() == 0:
        pytest.skip("root writes files without write permission")
    (folder / "deckhand.db").chmod(0o444)
    folder.chmod(0o555)
    return ReadOnly(str(folder / "deckhand.db"), folder, undo=[["chmod", "755", str(folder)]])


def _immutable_uri(folder: Path) -> ReadOnly:
    path = folder / "deckhand.db"
    return ReadOnly(f"sqlite:///file:{path}?mode=ro&immutable=1&uri=true", folder)


@pytest.fixture(params=["usb stick mounted read-only", "immutable file", "no write permission",
                        "read-only URI"])  # fmt: skip
def read_only(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[ReadOnly]:
    folder = tmp_path / "copy"
    folder.mkdir()
    record(folder / "deckhand.db", N_READ)
    ro = {
        "usb stick mounted read-only": lambda: _usb_stick(tmp_path, folder),
        "immutable file": lambda: _immutable(folder),
        "no write permission": lambda: _no_permission(folder),
        "read-only URI": lambda: _immutable_uri(folder),
    }[request.param]()
    yield ro
    for cmd in ro.undo:
        subprocess.run(cmd, check=False)


def test_a_read_only_database_is_read_by_sessions_export_and_replay_and_never_written(
    read_only: ReadOnly,
) -> None:
    before = snapshot(read_only.folder)
    assert list(before) == ["deckhand.db"]
    wrap = read_only.wrap
    sessions = deckhand("sessions", "--json", "--db", read_only.db, wrap=wrap)
    export = deckhand("export", "--db", read_only.db, "--session", "1", "--format", "jsonl",
                      "--out", "-", wrap=wrap)  # fmt: skip
    tlog = deckhand("export", "--db", read_only.db, "--session", "1", "--format", "tlog",
                    "--out", "/dev/null", wrap=wrap)  # fmt: skip
    listed, err = sessions.communicate(timeout=60)
    assert sessions.returncode == 0, err
    (summary,) = [json.loads(line) for line in listed.splitlines()]
    assert summary["counts"]["targets"] == N_READ and summary["ended_at_s"] is not None
    lines, err = export.communicate(timeout=60)
    assert export.returncode == 0, err
    seqs = [json.loads(ln)["seq"] for ln in lines.splitlines()]
    assert seqs == [data.targets(k).seq for k in range(N_READ)]
    _, err = tlog.communicate(timeout=60)
    assert tlog.returncode == 0 and f"{N_READ} MAVLink messages" in err, err
    sent = b"".join(encode(data.targets(k), k % 256) for k in range(N_READ))
    assert replayed(read_only) == Decoder().feed(sent)
    assert snapshot(read_only.folder) == before  # not a byte, not an mtime, no -wal or -shm


def replayed(ro: ReadOnly) -> list[object]:
    """What ``deckhand replay`` sends of the platform link, decoded."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.2)
    port = rx.getsockname()[1]
    proc = deckhand("replay", "--db", ro.db, "--session", "1", "--speed", "50",
                    "--out", f"p0=udpout:127.0.0.1:{port}", wrap=ro.wrap)  # fmt: skip
    got = bytearray()
    try:
        while proc.poll() is None:
            with contextlib.suppress(TimeoutError):
                got += rx.recv(65536)
        rx.setblocking(False)
        with contextlib.suppress(BlockingIOError):
            while chunk := rx.recv(65536):
                got += chunk
    finally:
        rx.close()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    return list(Decoder().feed(bytes(got)))
