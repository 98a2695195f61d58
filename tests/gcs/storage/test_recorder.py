"""The recorder against real databases: every row kept, values round-trip, batches commit."""

from __future__ import annotations

import asyncio
import json
import sqlite3
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gcs_test_data as helpers
import pytest
from sqlalchemy import Engine, event, func, select, text

from bridge.clock import run
from bridge.station.link_spec import LinkSpec
from gcs.live_recording import loss_line
from gcs.recorder import Recorder
from gcs.storage.convert import status_from_row, targets_from_row
from gcs.storage.db import open_database
from gcs.storage.models import Base
from gcs.storage.sessions import summary
from protocol import Ack, encode

T0 = 1.8e9
LINKS = (LinkSpec("p0", "udp::14600", "platform"), LinkSpec("heli", "udp::14550", "vehicle"))


@dataclass(frozen=True)
class RawChunk:
    link: str
    t: float
    data: bytes


@dataclass(frozen=True)
class PlatformMessage:
    link: str
    t: float
    msg: object


@dataclass(frozen=True)
class VehicleMessage:
    link: str
    t: float
    msg: object


@dataclass(frozen=True)
class LinkEvent:
    link: str
    t: float
    kind: str
    detail: str = ""


async def station_like(n: int) -> AsyncIterator[object]:
    """What Station.subscribe yields, at 20 Hz of loop time."""
    loop = asyncio.get_running_loop()
    conn = helpers.mav()
    yield LinkEvent("p0", loop.time(), "up")
    for k in range(n):
        await asyncio.sleep(0.05)
        m = helpers.targets(k)
        yield RawChunk("p0", loop.time(), encode(m, m.seq))
        yield PlatformMessage("p0", loop.time(), m)
        if k % 4 == 0:
            yield PlatformMessage("p0", loop.time(), helpers.status(k))
        data = helpers.mav_bytes(conn, k)
        yield RawChunk("heli", loop.time(), data)
        for msg in helpers.parse(data):
            yield VehicleMessage("heli", loop.time(), msg)
    yield PlatformMessage("p0", loop.time(), Ack(3, 2, 0, 9))
    yield LinkEvent("p0", loop.time(), "down", "timeout")


def count(engine: Engine, table: str) -> int:
    with engine.connect() as conn:
        t = Base.metadata.tables[table]
        return int(conn.execute(select(func.count()).select_from(t)).scalar_one())


def test_a_session_is_recorded_whole_and_reads_back(db_url: str) -> None:
    engine = open_database(db_url)
    n = 400

    async def main() -> Recorder:
        async with Recorder(engine, LINKS) as rec:
            await rec.consume(station_like(n), to_epoch=lambda t: 1.7e9 + t)
        return rec

    rec = run(main(), speedup=None)
    assert rec.rows_written["targets"] == count(engine, "targets") == n
    assert count(engine, "statuses") == n // 4
    assert count(engine, "raw_chunks") == 2 * n
    assert count(engine, "vehicle_messages") == n
    assert count(engine, "vehicle_positions") == len(range(1, n, 3))
    assert count(engine, "vehicle_attitudes") == len(range(2, n, 3))
    assert count(engine, "events") == 3  # up, ACK, down
    with engine.connect() as conn:
        trows = conn.execute(text("SELECT * FROM targets ORDER BY t_s, id")).mappings().all()
        assert [targets_from_row(r) for r in trows] == [helpers.targets(k) for k in range(n)]
        srows = conn.execute(text("SELECT * FROM statuses ORDER BY t_s")).mappings().all()
        assert [status_from_row(r) for r in srows] == [helpers.status(k) for k in range(0, n, 4)]
        s = summary(conn, rec.session_id)
        kinds = conn.execute(text("SELECT kind FROM events ORDER BY t_s, id")).scalars().all()
        hdg = conn.execute(text("SELECT heading_deg FROM vehicle_positions")).scalars().all()
    assert s.links == LINKS and s.ended_at_s is not None
    assert s.counts["targets"] == n and s.counts["raw_chunks"] == 2 * n
    assert kinds == ["link.up", "platform.ack", "link.down"]
    assert None in hdg and 90.0 in hdg
    engine.dispose()


async def test_rows_are_committed_without_being_asked(db_url: str) -> None:
    engine = await asyncio.to_thread(open_database, db_url)
    rec = Recorder(engine, LINKS)
    assert rec.commit_interval_s <= 0.25
    await rec.start()
    rec.platform("p0", time.time(), helpers.targets(1))
    deadline = time.monotonic() + 10
    while await asyncio.to_thread(count, engine, "targets") < 1:
        assert time.monotonic() < deadline, "the commit timer never wrote the row"
        await asyncio.sleep(0.02)
    assert rec.pending_rows == 0 and rec.commits >= 1
    await rec.close()
    engine.dispose()


async def test_a_failed_write_keeps_its_rows_for_the_next(db_url: str) -> None:
    engine = await asyncio.to_thread(open_database, db_url)
    rec = Recorder(engine, LINKS, commit_interval_s=3600)
    await rec.start()
    events = Base.metadata.tables["events"]
    with engine.begin() as conn:
        events.drop(conn)
    rec.event(1.0, "alarm", "test", {"why": "first"})
    await rec.flush()
    assert rec.write_errors == 1 and rec.pending_rows == 1 and rec.last_error
    rec.event(2.0, "alarm", "test", {"why": "second", "nan": float("nan")})
    with engine.begin() as conn:
        events.create(conn)
    await rec.flush()
    assert rec.pending_rows == 0 and rec.rows_written["events"] == 2
    await rec.close()
    with engine.connect() as conn:
        details = conn.execute(select(events.c.detail).order_by(events.c.t_s)).scalars().all()
    assert details == [{"why": "first"}, {"why": "second", "nan": None}]
    engine.dispose()


@pytest.mark.parametrize("interval", [0.05])
async def test_close_flushes_what_is_buffered(db_url: str, interval: float) -> None:
    engine = await asyncio.to_thread(open_database, db_url)
    rec = Recorder(engine, LINKS, commit_interval_s=interval)
    await rec.start()
    for k in range(500):
        rec.platform("p0", 1.0 + k, helpers.targets(k))
    await rec.close()
    assert count(engine, "targets") == 500 == rec.rows_written["targets"]
    engine.dispose()


def short_busy_timeout(engine: Engine) -> None:
    """Writers give up on a lock at once (the recorder's own is 10 s): the test need not wait."""

    def pragma(dbapi_conn: Any, _record: Any) -> None:
        dbapi_conn.execute("PRAGMA busy_timeout=0")

    event.listen(engine, "connect", pragma)
    engine.dispose()  # connections made from now on run it


async def test_a_locked_database_sheds_raw_first_and_records_the_hole(tmp_path: Path) -> None:
    path = tmp_path / "locked.sqlite"
    engine = await asyncio.to_thread(open_database, str(path))
    short_busy_timeout(engine)
    rec = Recorder(engine, LINKS, commit_interval_s=3600, max_backlog_rows=100)
    await rec.start()
    lock = sqlite3.connect(path, isolation_level=None)
    lock.execute("BEGIN EXCLUSIVE")  # another process holds the database
    for k in range(60):
        m = helpers.targets(k)
        rec.raw("p0", T0 + k, encode(m, m.seq))
        rec.platform("p0", T0 + k, m)
    await rec.flush()
    assert rec.write_errors == 1 and "locked" in (rec.last_error or "")
    assert rec.pending_rows == 100 and rec.rows_shed == {"raw_chunks": 20}
    for k in range(60, 120):
        rec.platform("p0", T0 + k, helpers.targets(k))
    await rec.flush()
    assert rec.pending_rows == 100
    # every raw chunk went first, then the oldest decoded rows
    assert rec.rows_shed == {"raw_chunks": 60, "targets": 20}
    lock.rollback()
    lock.close()
    await rec.flush()  # the database is back
    await rec.close()
    assert rec.lost_rows() == {"shed": 80}
    line = loss_line(rec)
    assert line is not None and "80 shed" in line and "raw_chunks=60 targets=20" in line
    with engine.connect() as conn:
        seqs = conn.execute(text("SELECT seq FROM targets ORDER BY t_s")).scalars().all()
        shed = conn.execute(
            text("SELECT t_s, source, detail FROM events WHERE kind = 'recorder.shed'")
        ).one()
    assert seqs == [helpers.targets(k).seq for k in range(20, 120)]
    assert count(engine, "raw_chunks") == 0
    detail = shed.detail if isinstance(shed.detail, dict) else json.loads(shed.detail)
    assert shed.source == "recorder" and shed.t_s == T0 + 119
    assert detail["rows"] == {"raw_chunks": 60, "targets": 20} and detail["total"] == 80
    assert (detail["from_t_s"], detail["to_t_s"]) == (T0, T0 + 59)
    assert detail["max_backlog_rows"] == 100
    engine.dispose()


async def test_nothing_lost_is_no_loss_line(tmp_path: Path) -> None:
    engine = await asyncio.to_thread(open_database, str(tmp_path / "fine.sqlite"))
    rec = Recorder(engine, LINKS, commit_interval_s=3600, max_backlog_rows=100)
    await rec.start()
    for k in range(300):  # more than the limit, but the database keeps up
        rec.platform("p0", T0 + k, helpers.targets(k))
        if k % 50 == 49:
            await rec.flush()
    await rec.close()
    assert rec.lost_rows() == {} and loss_line(rec) is None and rec.session_closed
    assert count(engine, "targets") == 300
    engine.dispose()


async def test_rows_unwritten_at_close_are_a_loss(tmp_path: Path) -> None:
    path = tmp_path / "gone.sqlite"
    engine = await asyncio.to_thread(open_database, str(path))
    short_busy_timeout(engine)
    rec = Recorder(engine, LINKS, commit_interval_s=3600)
    await rec.start()
    lock = sqlite3.connect(path, isolation_level=None)
    lock.execute("BEGIN EXCLUSIVE")
    for k in range(21):
        rec.platform("p0", T0 + k, helpers.targets(k))
    await rec.close()  # still locked: nothing can be written, not even the session's end
    lock.rollback()
    lock.close()
    assert rec.lost_rows() == {"unwritten": 21} and not rec.session_closed
    line = loss_line(rec)
    assert line is not None and "21 unwritten at close" in line and "not marked ended" in line
    assert "locked" in line
    engine.dispose()


async def test_untrusted_vehicle_messages_are_kept_but_not_typed(tmp_path: Path) -> None:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from bridge.station.events import VehicleMessage as StationVehicleMessage

    mav = mavlink.MAVLink(None, 1, 1)
    pos = mav.global_position_int_encode(0, 473977000, 85456000, 500000, 10000, 0, 0, 0, 0)
    engine = await asyncio.to_thread(open_database, str(tmp_path / "trust.sqlite"))
    rec = Recorder(engine, LINKS, commit_interval_s=3600)
    await rec.start()
    rec.add(StationVehicleMessage("heli", 1.0, pos), lambda t: T0 + t)
    rec.add(StationVehicleMessage("heli", 2.0, pos, trusted=False), lambda t: T0 + t)
    await rec.close()
    assert count(engine, "vehicle_messages") == 2  # everything heard, for the record
    assert count(engine, "vehicle_positions") == 1  # only the pinned vehicle's, as data
    engine.dispose()


def test_a_sessions_links_are_the_configurations_link_specs(tmp_path: Path) -> None:
    """One LinkSpec from the TOML file to the sessions table: no conversion between them."""
    from bridge.config import config_from_dict

    config = config_from_dict({"links": [
        {"name": "p0", "role": "platform", "url": "udp::14600"},
        {"name": "heli", "role": "vehicle", "url": "/dev/ttyUSB0", "baud": 115200},
    ]})  # fmt: skip
    assert all(type(lk) is LinkSpec for lk in config.links)
    engine = open_database(f"sqlite:///{tmp_path / 'links.sqlite'}")

    async def main() -> int:
        async with Recorder(engine, config.links) as rec:
            return rec.session_id

    try:
        session_id = run(main(), speedup=None)
        with engine.connect() as conn:
            links = summary(conn, session_id).links
    finally:
        engine.dispose()
    assert links == (config.links[0], LinkSpec("heli", "/dev/ttyUSB0", "vehicle"))  # no baud kept
