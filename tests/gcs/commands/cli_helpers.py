"""Running ``deckhand`` as an operator does: a subprocess in a folder of its own."""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
from pathlib import Path

DECKHAND = shutil.which("deckhand") or "deckhand"


def environ(db: str | None = None) -> dict[str, str]:
    """This process's environment (PYTHONPATH included) with DECKHAND_DB set or removed."""
    env = {k: v for k, v in os.environ.items() if k != "DECKHAND_DB"}
    if db is not None:
        env["DECKHAND_DB"] = db
    return env


def deckhand(
    *args: str, cwd: Path, db_env: str | None = None, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [DECKHAND, *args],
        cwd=cwd,
        env=environ(db_env),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_error_line(run: subprocess.CompletedProcess[str], command: str) -> str:
    """The one stderr line of a refused command (``deckhand CMD: error: ...``)."""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr, run.stderr
    assert lines[0].startswith(f"deckhand {command}: error: "), lines[0]
    return lines[0]


def table_count(db: Path, table: str) -> int:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as conn:
        (n,) = conn.execute(f"SELECT count(*) FROM {table}").fetchone()
    return int(n)
