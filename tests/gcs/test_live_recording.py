"""The recording loop: one gap on a real link into a real SQLite file; the log line formats."""

from __future__ import annotations

import asyncio
import io
import json
import logging
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import Engine, event

from bridge.clock import run
from bridge.links import open_link
from bridge.station.station import LinkSpec, Station
from gcs.live_recording import Recording, record
from gcs.logsetup import setup_logging
from gcs.recorder import Recorder
from gcs.storage.db import open_database
from protocol import Targets, encode


def slow_commits(engine: Engine, delay_s: float) -> None:
    """Every commit takes ``delay_s`` of real time in the recorder's worker (a slow disk).

    Meanwhile a virtual clock runs on with the links: the case in which a gap counted from
    what the recorder has drained, rather than from arrival stamps, appears out of nothing.
    """

    @event.listens_for(engine, "commit")
    def slow(conn: object) -> None:
        time.sleep(delay_s)


def frame(seq: int) -> bytes:
    points = tuple((32.0 + k * 1e-5, 118.8 + k * 2e-5) for k in range(8))
    return encode(Targets(points, 1.5, -0.25, 12.5, seq % 256), seq % 256)


async def _send_with_a_gap(station: Station) -> None:
    """TARGETS at 20 Hz for 2 s, nothing for a second, then 2 s more (on the run's clock)."""
    addr = station.links["platform"].local_address
    assert addr is not None
    tx = await open_link(f"udpout:{addr[0]}:{addr[1]}")
    loop = asyncio.get_running_loop()
    start = loop.time()
    schedule = [k * 0.05 for k in range(40)] + [3.0 + k * 0.05 for k in range(40)]
    for seq, at in enumerate(schedule):
        await asyncio.sleep(max(0.0, start + at - loop.time()))
        tx.send(frame(seq))
    await asyncio.sleep(0.2)
    await tx.close()


def test_a_one_second_gap_is_one_silent_and_one_active_event(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    db = tmp_path / "gap.sqlite"
    engine = open_database(f"sqlite:///{db}")
    slow_commits(engine, 0.02)

    async def main() -> Recording:
        station = Station([LinkSpec("platform", "udp:127.0.0.1:0", "platform")], silence_s=0.5)
        sub = station.subscribe("recorder", maxsize=100_000)
        recorder = Recorder(engine, (), commit_interval_s=0.2)
        # The session first: on the virtual clock, time runs on while the worker opens the
        # database, and a started station with nothing sending would (rightly) fall silent.
        await recorder.start()
        await station.start()
        stop = asyncio.Event()
        task = asyncio.create_task(record(station, recorder, stop, subscription=sub))
        await _send_with_a_gap(station)
        await station.stop()
        stop.set()
        rec = await task
        await recorder.close()
        return rec

    try:
        with caplog.at_level(logging.INFO, logger="deckhand"):
            rec = run(main(), speedup=None)
    finally:
        engine.dispose()
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "SELECT kind, source, detail FROM events WHERE kind LIKE 'link.%' ORDER BY t_s"
        ).fetchall()
        (targets,) = conn.execute("SELECT count(*) FROM targets").fetchone()
    assert targets == 80
    gaps = [(kind, src, json.loads(d)) for kind, src, d in rows if kind not in ("link.up",
            "link.down", "link.peer_up", "link.peer_down")]  # fmt: skip
    assert [(kind, src) for kind, src, _ in gaps] == [
        ("link.silent", "platform"),
        ("link.active", "platform"),
    ]
    assert 0.5 < gaps[0][2]["gap_s"] < 1.05
    assert gaps[1][2]["gap_s"] == pytest.approx(1.05)
    assert gaps[1][2]["text"].startswith("data again after")
    lines = [r.getMessage() for r in caplog.records if r.name == "deckhand.log"]
    said = [ln.split()[1] for ln in lines if ln.startswith(("link silent", "link active"))]
    assert said == ["silent", "active"]
    assert rec.gaps == 1


@pytest.fixture
def restore_logging() -> Iterator[None]:
    """setup_logging changes the process-wide 'deckhand' logger: put it back afterwards."""
    root = logging.getLogger("deckhand")
    saved = (root.handlers[:], root.level, root.propagate)
    yield
    root.handlers[:], root.level, root.propagate = saved[0], saved[1], saved[2]


def _capture(fmt: str) -> str:
    setup_logging("info", fmt)
    root = logging.getLogger("deckhand")
    buf = io.StringIO()
    handler = root.handlers[0]
    assert isinstance(handler, logging.StreamHandler)
    handler.setStream(buf)
    logging.getLogger("deckhand.log").info("status session=%d rows=%d", 3, 120)
    logging.getLogger("deckhand.log").debug("not shown at info")
    return buf.getvalue()


def test_log_lines_are_key_value_or_json(restore_logging: None) -> None:
    kv = _capture("kv").strip()
    assert kv.startswith("ts=") and kv.endswith(
        "level=info logger=deckhand.log status session=3 rows=120"
    )
    assert "\n" not in kv
    obj = json.loads(_capture("json"))
    assert obj["level"] == "info" and obj["msg"] == "status session=3 rows=120"
    assert obj["logger"] == "deckhand.log" and isinstance(obj["ts"], float)


@pytest.mark.parametrize(
    ("kind", "detail", "level"),
    [
        ("invalid", "TARGETS seq 3: points[1].lat is inf (not finite)", logging.WARNING),
        ("error", "bind failed", logging.WARNING),
        ("down", "closed", logging.INFO),
        ("up", "", logging.INFO),
    ],
)
def test_refused_input_is_logged_as_a_warning(
    caplog: pytest.LogCaptureFixture, kind: str, detail: str, level: int
) -> None:
    from bridge.links.events import LinkEvent
    from gcs.live_recording import _note

    with caplog.at_level(logging.INFO, logger="deckhand"):
        _note(None, LinkEvent("platform", 1.0, kind, detail))  # type: ignore[arg-type]
    (record,) = caplog.records
    assert record.levelno == level and f"kind={kind}" in record.getMessage()
