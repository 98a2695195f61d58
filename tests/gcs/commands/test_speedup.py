"""``--speedup N`` is for simulation: with a serial line (a real radio; a pseudo-terminal is a
simulator's and allowed) or MAVSDK it is one line and exit 2, before anything is opened."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


def deckhand(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "gcs.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    ("args", "said"),
    [
        (("bridge", "--platform", "udp:127.0.0.1:0", "--vehicle", "serial:/dev/ttyUSB7:57600",
          "--speedup", "5"), "link vehicle (serial:/dev/ttyUSB7:57600) is serial"),
        (("bridge", "--platform", "/dev/ttyUSB7", "--vehicle", "udp:127.0.0.1:0",
          "--speedup", "2"), "is serial"),
        (("bridge", "--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0",
          "--speedup", "0"), "--speedup must be positive"),
        (("bridge", "--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0",
          "--flavor", "px4", "--backend", "mavsdk", "--speedup", "3"), "MAVSDK keeps real time"),
        (("sim", "platform", "--out", "serial:/dev/ttyUSB7", "--speedup", "4"), "is serial"),
        (("sim", "platform", "--gs", "/dev/ttyUSB7", "--speedup", "max"), "is serial"),
    ],
)  # fmt: skip
def test_speedup_is_refused_where_time_is_real(
    args: tuple[str, ...], said: str, tmp_path: Path
) -> None:
    run = deckhand(*args, *(("--db", f"sqlite:///{tmp_path}/x.sqlite") if args[0] == "bridge"
                            else ()))  # fmt: skip
    assert run.returncode == 2, (run.stdout, run.stderr)
    assert run.stderr.count("\n") == 1 and said in run.stderr, run.stderr
    assert not (tmp_path / "x.sqlite").exists()  # refused before the database was opened
