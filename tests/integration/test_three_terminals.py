"""The README's three terminals, as subprocesses: a fresh database, the survey imported, the
simulated platform and helicopter, and ``deckhand bridge --start`` flying four buckets.

The commands are the README's (docs/simulation.md, "Three terminals"), with free loopback
ports instead of the fixed ones (other runs on this machine may hold those) and
``--speedup 2`` on all three: the three clocks run at the same scaled rate. Faster is not
safe on a loaded machine: a process held up for 50 ms at ``--speedup 5`` delivers its frames
a quarter of a second late on the others' clocks, and the jump gate rejects them (one such
run on two busy cores lost the last bucket to the missing-targets hold).
"""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import pytest
from test_bridge import free_udp_port

from sim_vehicle.platform.world import PlatformSim

ROOT = Path(__file__).resolve().parents[2]
OFFSETS = ROOT / "examples" / "sim-offsets.csv"
SPEEDUP = "2"
#: Wall seconds the whole mission may take at --speedup 2 (it took 190 s at a load of 6-12).
MISSION_WALL_S = 720


class Lines:
    """A process's standard error read line by line in a thread (so its pipe never fills),
    with an event set once every one of ``wanted`` has appeared in some line."""

    def __init__(self, stream: IO[str], wanted: tuple[str, ...]) -> None:
        self.lines: list[str] = []
        self.ready = threading.Event()
        self._wanted = set(wanted)
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: IO[str]) -> None:
        for line in stream:
            self.lines.append(line)
            self._wanted = {w for w in self._wanted if w not in line}
            if not self._wanted:
                self.ready.set()

    def text(self) -> str:
        self._thread.join(timeout=10)
        return "".join(self.lines)


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[str]]]:
    started: list[subprocess.Popen[str]] = []
    yield started
    for p in started:
        if p.poll() is None:
            p.terminate()
    for p in started:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


def test_the_offsets_file_is_the_simulated_platforms() -> None:
    rows = OFFSETS.read_text().split()
    assert rows[0] == "point,forward_m,right_m"
    found = [tuple(float(v) for v in row.split(",")[1:]) for row in rows[1:]]
    true = PlatformSim().geometry.survey_offsets()
    assert len(found) == 8
    assert all(
        abs(a - b) < 1e-3
        for f, t in zip(found, true, strict=True)
        for a, b in zip(f, t, strict=True)
    )


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_three_terminals_fly_four_buckets(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[str]]
) -> None:
    env = {k: v for k, v in os.environ.items() if k != "DECKHAND_DB"}  # the default: ./deckhand.db
    deckhand = [python_exe, "-m", "gcs.cli"]
    run = {"cwd": tmp_path, "env": env, "text": True}
    survey = subprocess.run(
        [*deckhand, "survey", "--import", str(OFFSETS)], capture_output=True, **run
    )
    assert survey.returncode == 0, survey.stderr
    platform, vehicle, deck = free_udp_port(), free_udp_port(), free_udp_port()

    bridge = subprocess.Popen(
        [*deckhand, "bridge", "--platform", f"udp:127.0.0.1:{platform}",
         "--vehicle", f"udp:127.0.0.1:{vehicle}", "--start", "--speedup", SPEEDUP],
        stderr=subprocess.PIPE, **run,
    )  # fmt: skip
    procs.append(bridge)
    assert bridge.stderr is not None
    log = Lines(bridge.stderr, ("link=platform kind=up", "link=vehicle kind=up"))
    assert log.ready.wait(60), log.text()  # its listeners are bound: the simulators may send
    procs.append(subprocess.Popen(
        [*deckhand, "sim", "platform", "--gs", f"udpout:127.0.0.1:{platform}",
         "--out", f"udpout:127.0.0.1:{deck}", "--speedup", SPEEDUP],
        stderr=subprocess.DEVNULL, **run,
    ))  # fmt: skip
    procs.append(subprocess.Popen(
        [*deckhand, "sim", "heli", "--mavlink", f"udpout:127.0.0.1:{vehicle}",
         "--deck-from", f"udp:127.0.0.1:{deck}", "--speedup", SPEEDUP],
        stderr=subprocess.DEVNULL, **run,
    ))  # fmt: skip

    status = bridge.wait(timeout=MISSION_WALL_S)  # it ends by itself: landed and disarmed
    text = log.text()
    assert status == 0, text[-4000:]
    assert "stopped phase=done delivered=4 attempts=4" in text, text[-4000:]
    with sqlite3.connect(tmp_path / "deckhand.db") as conn:
        details = [json.loads(d) for (d,) in conn.execute(
            "select detail from events where kind = 'mission.state' order by id")]  # fmt: skip
        (source,) = conn.execute("select source from sessions").fetchone()
    assert [d["name"] for d in details][-1] == "done"
    assert source == "bridge"
