"""The demo's session as an operator finds it afterwards: in the one default database (or
``$DECKHAND_DB``), timed in the run's own clock (here the virtual one) like its tlog, closed
and reported on SIGTERM or Ctrl-C, and its tlog holding both directions, which the real
``mavlogdump.py`` shows. Real ``deckhand`` subprocesses, real SQLite files."""

from __future__ import annotations

import json
import shutil
import signal
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from cli_helpers import DECKHAND, deckhand, environ, table_count
from pymavlink import mavutil

pytestmark = pytest.mark.timeout(240)
DEMO_S = 40.0  # simulated seconds: preflight, arming, the climb, the first set-points


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder in which ``deckhand demo --headless --duration 40`` ran with no --db."""
    where = tmp_path_factory.mktemp("demo")
    done = deckhand("demo", "--headless", "--duration", f"{DEMO_S:g}", cwd=where, timeout=200)
    assert done.returncode == 1, done.stderr  # ended by --duration: not all four delivered
    assert json.loads(done.stdout)["ended"] == "duration"
    return where


def sessions(where: Path, db_env: str | None = None) -> list[dict[str, object]]:
    done = deckhand("sessions", "--json", cwd=where, db_env=db_env)
    assert done.returncode == 0, done.stderr
    return [json.loads(line) for line in done.stdout.splitlines()]


def tlog_stamps(path: Path) -> list[float]:
    log = mavutil.mavlink_connection(str(path))
    stamps = []
    while (msg := log.recv_match()) is not None:
        stamps.append(msg._timestamp)
    log.close()
    return stamps


def test_sessions_after_the_demo_lists_it_in_the_runs_own_clock(demo_dir: Path) -> None:
    assert (demo_dir / "deckhand.db").exists()
    (s,) = sessions(demo_dir)
    assert s["source"] == "demo" and s["ended_at_s"] is not None
    tlog = demo_dir / "s.tlog"
    done = deckhand("export", "--session", "1", "--format", "tlog", "--out", str(tlog),
                    cwd=demo_dir)  # fmt: skip
    assert done.returncode == 0, done.stderr
    stamps = tlog_stamps(tlog)
    started, ended = float(s["started_at_s"]), float(s["ended_at_s"])  # type: ignore[arg-type]
    # The virtual clock ran 40 s in a few real ones: the session lasts what its rows span.
    assert DEMO_S <= float(s["duration_s"]) <= DEMO_S + 2  # type: ignore[arg-type]
    assert started <= stamps[0] and stamps[-1] <= ended
    assert ended - stamps[-1] < 1.0 and stamps[0] - started < 1.0


def test_the_tlog_holds_both_directions_in_order_as_mavlogdump_shows(demo_dir: Path) -> None:
    tlog = demo_dir / "both.tlog"
    done = deckhand("export", "--session", "1", "--format", "tlog", "--out", str(tlog),
                    cwd=demo_dir)  # fmt: skip
    assert done.returncode == 0, done.stderr
    dump = shutil.which("mavlogdump.py")
    assert dump is not None, "pymavlink's mavlogdump.py is not installed"
    kinds = "SET_POSITION_TARGET_GLOBAL_INT,COMMAND_LONG,HEARTBEAT"
    shown = subprocess.run([dump, "--types", kinds, str(tlog)], capture_output=True, text=True,
                           timeout=120, env=environ())  # fmt: skip
    assert shown.returncode == 0, shown.stderr
    lines = shown.stdout.splitlines()
    setpoints = [ln for ln in lines if "SET_POSITION_TARGET_GLOBAL_INT" in ln]
    assert len(setpoints) > 10 and "lat_int" in setpoints[0]
    assert any("COMMAND_LONG" in ln for ln in lines)  # the arming and take-off commands
    assert any("type : 6" in ln for ln in lines)  # the bridge's own HEARTBEAT (MAV_TYPE_GCS)
    assert any("type : 4" in ln for ln in lines)  # the helicopter's (MAV_TYPE_HELICOPTER)
    stamps = tlog_stamps(tlog)
    assert stamps == sorted(stamps)


def test_the_demo_records_where_deckhand_db_says(tmp_path: Path) -> None:
    db = tmp_path / "elsewhere" / "ops.sqlite"
    db.parent.mkdir()
    work = tmp_path / "work"
    work.mkdir()
    done = deckhand("demo", "--headless", "--duration", "5", cwd=work, db_env=str(db))
    assert done.returncode == 1, done.stderr
    assert json.loads(done.stdout)["db"] == f"sqlite:///{db}"
    assert list(work.iterdir()) == []
    (s,) = sessions(work, db_env=str(db))
    assert s["source"] == "demo"


def await_recording(db: Path, proc: subprocess.Popen[str]) -> None:
    """Until the demo's session holds some of the helicopter's messages."""
    while proc.poll() is None:
        try:
            if db.exists() and table_count(db, "vehicle_messages") > 50:
                return
        except sqlite3.OperationalError:
            pass  # the schema is still being made
        time.sleep(0.05)
    raise AssertionError(f"the demo ended first: {proc.returncode}")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_closes_the_headless_demos_session_and_writes_the_report(
    tmp_path: Path, sig: signal.Signals
) -> None:
    report = tmp_path / "report.json"
    demo = subprocess.Popen([DECKHAND, "demo", "--headless", "--report", str(report)],
                            cwd=tmp_path, env=environ(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    await_recording(tmp_path / "deckhand.db", demo)
    demo.send_signal(sig)
    out, err = demo.communicate(timeout=120)
    assert demo.returncode == 128 + sig, err
    assert "Traceback" not in err
    assert json.loads(out)["ended"] == sig.name == json.loads(report.read_text())["ended"]
    (s,) = sessions(tmp_path)
    assert s["ended_at_s"] is not None
    listed = deckhand("sessions", cwd=tmp_path)
    assert "(not closed)" not in listed.stdout
