"""The daemon with its database locked mid-run under a flood: a bounded backlog, raw shed first."""

from __future__ import annotations

import json
import re
import socket
import sqlite3
import threading
import time
from pathlib import Path

import gcs_test_data as data
from daemon_helpers import Daemon, count, free_udp_port, query, wait_until

from protocol import encode

MAX_ROWS = 1000


class Flood:
    """One sender: TARGETS at 20 Hz and, between them, junk datagrams (raw chunks only)."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.targets = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        junk = bytes(range(1, 65))  # no frame's magic in it
        while not self._stop.is_set():
            frame = encode(data.targets(self.targets), self.targets % 256)
            self.sock.sendto(frame, ("127.0.0.1", self.port))
            self.targets += 1
            for _ in range(20):
                self.sock.sendto(junk, ("127.0.0.1", self.port))
            time.sleep(0.05)

    def __enter__(self) -> Flood:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(5)
        self.sock.close()


def test_a_locked_database_bounds_the_backlog_sheds_raw_first_and_fails_the_run(
    tmp_path: Path,
) -> None:
    db = tmp_path / "rec.sqlite"
    port = free_udp_port()
    args = ["--platform", f"udp:127.0.0.1:{port}", "--db", str(db), "--status-interval", "0.5",
            "--max-backlog-rows", str(MAX_ROWS)]  # fmt: skip
    with Daemon(tmp_path, args) as d, Flood(port):
        d.wait_log(r"started session=1")
        wait_until(lambda: count(db, "targets") >= 10, 30, "rows written before the lock")
        lock = sqlite3.connect(db, isolation_level=None)
        lock.execute("BEGIN EXCLUSIVE")  # another process holds the database
        try:
            shed_at = d.wait_log(r"backlog full, shedding rows", timeout_s=60).end()
            d.wait_log(r"status session=1 .* rows_shed=[1-9]", timeout_s=30, after=shed_at)
        finally:
            lock.rollback()
            lock.close()
        d.wait_log(r"writing again after shedding", timeout_s=60)
        rc = d.stop()
    log = d.text()
    assert rc == 1, log
    last = log.strip().splitlines()[-1]
    assert re.fullmatch(
        r"deckhand log: error: session 1 is incomplete: \d+ shed from the full backlog "
        r"\(raw_chunks=\d+\).*",
        last,
    ), last
    pending = [int(p) for p in re.findall(r"status session=1 rows=\d+ pending=(\d+) ", log)]
    assert pending and max(pending) <= MAX_ROWS
    shed = query(db, "SELECT detail FROM events WHERE kind = 'recorder.shed'")
    assert len(shed) == 1
    detail = json.loads(str(shed[0][0]))
    assert list(detail["rows"]) == ["raw_chunks"] and detail["total"] > 0
    assert detail["from_t_s"] < detail["to_t_s"]
