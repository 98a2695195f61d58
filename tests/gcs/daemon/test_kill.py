"""SIGKILL at random moments, 20 times, on one database that the daemon keeps recording into.

After every kill the database opens, passes ``PRAGMA integrity_check``, has only grown, and
(for the half of the kills made once the daemon had committed) lacks at most about one commit
interval of the newest data.
"""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from daemon_helpers import Daemon, Senders, count, free_udp_port, query, wait_until

pytestmark = pytest.mark.slow

COMMIT_S = 0.25  # the default commit interval (bridge.config.RecorderConfig)
SLACK_S = 1.0  # scheduling noise on a shared machine, on top of one interval
TABLES = ("sessions", "raw_chunks", "targets", "vehicle_messages", "events")


def _totals(db: Path) -> dict[str, int]:
    return {t: count(db, t) for t in TABLES}


def test_sigkill_at_random_moments_loses_at_most_one_commit_interval(tmp_path: Path) -> None:
    rng = random.Random(20261213)
    db = tmp_path / "kill.sqlite"
    p_udp, p_heli = free_udp_port(), free_udp_port()
    args = [
        "--platform", f"udp:127.0.0.1:{p_udp}", "--vehicle", f"udp:127.0.0.1:{p_heli}",
        "--db", str(db), "--log-level", "info",
    ]  # fmt: skip
    senders = Senders(p_udp, p_heli).start()
    before = dict.fromkeys(TABLES, 0)
    checked_loss = 0
    losses: list[float] = []
    try:
        for i in range(20):
            with Daemon(tmp_path, args) as d:
                if i % 2:  # while recording: between (or during) commits
                    sid = int(d.wait_log(r"started session=(\d+)").group(1))
                    wait_until(
                        lambda s=sid: count(db, "raw_chunks", "session_id = ?", s) > 0,
                        30,
                        "a first commit",
                    )
                    time.sleep(rng.uniform(0.05, 1.0))
                else:  # anywhere in start-up: imports, migrations, session row, links
                    time.sleep(rng.uniform(0.05, 1.2))
                killed_at = time.time()
                d.proc.send_signal(signal.SIGKILL)
                d.proc.wait(10)
                log = d.text()
            assert "Traceback" not in log
            if not db.exists():
                continue
            assert query(db, "PRAGMA integrity_check") == [("ok",)]
            after = _totals(db)
            assert all(after[t] >= before[t] for t in TABLES), (before, after)
            before = after
            if i % 2:
                newest = query(db, "SELECT max(t_s) FROM raw_chunks WHERE session_id = ?", sid)
                assert newest[0][0] is not None
                losses.append(killed_at - float(newest[0][0]))
                assert losses[-1] <= COMMIT_S + SLACK_S
                checked_loss += 1
    finally:
        senders.close()
    print(f"newest committed data before each kill, s: {sorted(round(x, 3) for x in losses)}")
    assert checked_loss == 10
    out = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "sessions", "--db", str(db)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert out.returncode == 0 and "(not closed)" in out.stdout
