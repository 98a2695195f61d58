"""The whole demo, headless, on the virtual clock: four buckets in both flavours, recorded."""

from __future__ import annotations

import json
import logging
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from demo_helpers import run_virtual
from sqlalchemy import event

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from gcs.storage.db import open_database

REPORT_KEYS = {"buckets_delivered", "grab_attempts", "mission_time_s", "tracking_error_m",
               "platform_link", "db"}  # fmt: skip


@pytest.mark.slow  # a whole mission
@pytest.mark.timeout(120)
@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_full_demo_delivers_four_buckets_and_records_them(flavor: str, tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'demo.sqlite'}"
    engine = open_database(url)
    records: list[Record] = []
    try:
        report = run_virtual(
            DemoOptions(flavor=flavor), DemoRun(duration_s=600, engine=engine, db_url=url), records
        )
    finally:
        engine.dispose()
    assert set(report) >= REPORT_KEYS
    assert report["buckets_delivered"] == 4, report
    assert report["phase"] == "done" and report["ended"] == "finished"
    assert report["grab_attempts"] >= 4
    assert report["simulator_cargo"]["delivered_to"] == {1: 5, 2: 6, 3: 7, 4: 8}
    assert 100 < report["mission_time_s"] < 600
    err = report["tracking_error_m"]
    assert 0 < err["rms"] <= err["p95"] <= err["max"] < 0.4
    link = report["platform_link"]
    assert link["sent"] > 20 * report["mission_time_s"] * 0.9
    assert link["sent"] - 5 <= link["received"] <= link["sent"]
    assert link["crc_errors"] == 0
    assert report["db"] == url
    with sqlite3.connect(tmp_path / "demo.sqlite") as db:
        states = [json.loads(d)["name"] for (d,) in db.execute(
            "select detail from events where kind = 'mission.state' order by t_s")]  # fmt: skip
        assert states[0] == "preflight" and states[-1] == "done"
        assert states.count("grab") >= 4 and states.count("release") == 4
        (operator,) = db.execute("select count(*) from events where kind = 'mission.operator'")
        assert operator[0] == 1
        (targets,) = db.execute("select count(*) from targets")
        (statuses,) = db.execute("select count(*) from statuses")
        # every platform message the station decoded is in the database (the ACK is an event);
        # the report is taken as the run ends, so a few more may arrive before the teardown
        assert link["received"] <= targets[0] + statuses[0] + 1 <= link["received"] + 10
    assert [r.name for r in records if r.kind == "state"] == states


@pytest.mark.slow  # a whole mission
@pytest.mark.timeout(120)
def test_the_demo_on_the_virtual_clock_reports_no_silence(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """Nothing is cut, so no link is silent, even on a disk whose commits take real time.

    The virtual clock runs on while the recorder's worker commits; only a detector that
    compares arrival stamps with the same clock (the station's) stays quiet through that.
    """
    url = f"sqlite:///{tmp_path / 'quiet.sqlite'}"
    engine = open_database(url)

    @event.listens_for(engine, "commit")
    def slow_disk(conn: object) -> None:
        time.sleep(0.03)  # each commit takes real time (the virtual clock waits for it)

    try:
        with caplog.at_level(logging.INFO, logger="deckhand"):
            report = run_virtual(DemoOptions(), DemoRun(duration_s=60, engine=engine, db_url=url))
    finally:
        engine.dispose()
    assert report["ended"] == "duration" and report["phase"] not in ("idle", "preflight")
    said = [r.getMessage() for r in caplog.records]
    assert [m for m in said if m.startswith(("link silent", "link active", "link resumed"))] == []
    with sqlite3.connect(tmp_path / "quiet.sqlite") as db:
        kinds = [k for (k,) in db.execute("select distinct kind from events")]
        (targets,) = db.execute("select count(*) from targets").fetchone()
    assert "link.peer_up" in kinds and targets > 20 * 50  # recorded, and the links were watched
    assert not {"link.silent", "link.active", "link.resumed"} & set(kinds)


@pytest.mark.timeout(120)
def test_demo_command_duration_ends_early_with_a_report(tmp_path: Path, python_exe: str) -> None:
    out = tmp_path / "report.json"
    db = tmp_path / "d.sqlite"
    proc = subprocess.run(
        [
            python_exe,
            "-m",
            "gcs.cli",
            "demo",
            "--headless",
            "--speedup",
            "0",
            "--duration",
            "60",
            "--report",
            str(out),
            "--db",
            f"sqlite:///{db}",
            "--seed",
            "3",
        ],
        capture_output=True,
        text=True,
        timeout=110,
    )
    assert proc.returncode == 1, proc.stderr
    report = json.loads(out.read_text())
    assert json.loads(proc.stdout) == report
    assert report["ended"] == "duration" and report["buckets_delivered"] < 4
    assert report["phase"] not in ("idle", "preflight")  # it got past the preflight by 60 s
    assert 55 <= report["mission_time_s"] <= 61
    assert str(db) in proc.stderr


def test_demo_command_misuse_is_one_line(python_exe: str) -> None:
    proc = subprocess.run(
        [python_exe, "-m", "gcs.cli", "demo", "--headless", "--speedup", "-2"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "--speedup" in proc.stderr


@pytest.mark.timeout(60)
def test_demo_on_the_scaled_clock_gets_airborne_over_real_sockets() -> None:
    """The same system on ScaledTimeLoop (real waits, 8x): the path the console demo takes."""
    from bridge import clock
    from gcs.demo.run import run_demo

    records: list[Record] = []

    async def script(ctx: DemoContext) -> None:
        ctx.system.pilot.add_listener(records.append)

    run = DemoRun(
        duration_s=120,
        script=script,
        until=lambda c: c.system.pilot.mission.phase.value in ("align", "descend"),
    )
    report = clock.run(run_demo(DemoOptions(), run), speedup=8.0, elastic=True)
    assert report["ended"] == "until", report
    states = [r.name for r in records if r.kind == "state"]
    assert {"runup", "takeoff", "climb_out", "transit"} <= set(states)
    link = report["platform_link"]
    assert link["received"] > 0.9 * link["sent"] > 500
