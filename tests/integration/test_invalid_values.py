"""CRC-valid platform frames with values no platform sends, injected mid-flight (virtual clock):
the bridge refuses each one where it enters, raises one alarm for it, and flies on."""

from __future__ import annotations

import asyncio
import math
import sqlite3
import struct
from pathlib import Path

import pytest
from demo_helpers import names, phase_is, run_virtual, wait_for

from bridge.mission import Record
from bridge.station.station import LinkEvent, PlatformMessage
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from gcs.storage.db import open_database
from protocol import Status, Targets, encode
from protocol.crc import CRC16

pytestmark = pytest.mark.timeout(120)

INF, NAN = float("inf"), float("nan")


def envelope(msg_id: int, seq: int, payload: bytes) -> bytes:
    """A whole frame around any payload, its CRC valid: what a forger or a broken sender makes."""
    body = bytes((msg_id, seq, len(payload))) + payload
    return b"\xeb\x90" + body + struct.pack("<H", CRC16(body))


def targets_with_lat1(t: Targets, lat1: float) -> bytes:
    """The true TARGETS of this moment with lat1 replaced (the deltas still from the true lat1)."""
    payload = bytearray(encode(t, 0)[5:-2])
    payload[0:8] = struct.pack("<d", lat1)
    return envelope(0x01, (t.seq + 1) & 0xFF, bytes(payload))


def status_with_alt(s: Status, alt: float) -> bytes:
    payload = bytearray(encode(s, 0)[5:-2])
    payload[16:20] = struct.pack("<f", alt)
    return envelope(0x02, (s.seq + 1) & 0xFF, bytes(payload))


def delivered(ctx: DemoContext) -> bool:
    return len(ctx.system.pilot.mission.report.delivered) >= 1


def test_inf_and_nan_frames_mid_mission_are_refused_with_one_alarm_each(tmp_path: Path) -> None:
    records: list[Record] = []
    events: list[LinkEvent] = []
    frames: list[bytes] = []
    seen: dict[str, object] = {}

    async def script(ctx: DemoContext) -> None:
        station = ctx.system.station
        sub = station.subscribe("test", kinds=[PlatformMessage, LinkEvent], maxsize=100_000)
        await wait_for(ctx, phase_is(ctx, "transit", "align", "descend"))  # in the air
        latest: dict[type, object] = {}

        async def inject(make: object) -> None:
            for event in sub.drain():
                if isinstance(event, PlatformMessage):
                    latest[type(event.msg)] = event.msg
                elif isinstance(event, LinkEvent):
                    events.append(event)
            frame = make(latest)  # type: ignore[operator]
            frames.append(frame)
            station.feed("platform", frame)
            await asyncio.sleep(2.5)  # past the pilot's one-alarm-a-second per link

        await inject(lambda m: targets_with_lat1(m[Targets], INF))
        await inject(lambda m: targets_with_lat1(m[Targets], NAN))
        await inject(lambda m: status_with_alt(m[Status], NAN))
        events.extend(e for e in sub.drain() if isinstance(e, LinkEvent))
        seen["invalid_values"] = station.link_stats("platform").invalid_values
        seen["line"] = station.link_stats("platform").line()
        sp = ctx.system.pilot.setpoint
        seen["setpoint"] = None if sp is None else (sp.lat_deg, sp.lon_deg, sp.alt_m)

    url = f"sqlite:///{tmp_path / 'run.sqlite'}"
    engine = open_database(url)
    try:
        run = DemoRun(engine=engine, db_url=url, script=script, until=delivered)
        report = run_virtual(DemoOptions(), run, records)
    finally:
        engine.dispose()

    assert report["ended"] == "until" and report["buckets_delivered"] >= 1, report
    alarms = [r for r in records if r.kind == "alarm" and r.name == "invalid values"]
    assert [a.detail.split(": ", 2)[2] for a in alarms] == [
        "points[1].lat is inf (not finite)",
        "points[1].lat is nan (not finite)",
        "antenna_alt_m is nan (not finite)",
    ]
    assert all(a.detail.startswith("platform: ") for a in alarms)
    assert [e.kind for e in events if e.kind == "invalid"] == ["invalid"] * 3
    assert not [r for r in records if "not finite" in r.detail and r.name != "invalid values"]
    assert seen["invalid_values"] == 3 and "invalid 3" in str(seen["line"])
    assert seen["setpoint"] is not None and all(map(math.isfinite, seen["setpoint"]))  # type: ignore[arg-type]
    assert report["platform_link"]["invalid_values"] == 3

    with sqlite3.connect(tmp_path / "run.sqlite") as db:
        raw = b"".join(d for (d,) in db.execute("select data from raw_chunks where not outgoing"))
        assert all(f in raw for f in frames)  # the bytes are kept
        (bad_targets,) = db.execute(
            "select count(*) from targets where lat1_deg is null or abs(lat1_deg) > 90"
        ).fetchone()
        (bad_status,) = db.execute(
            "select count(*) from statuses where antenna_alt_m is null or antenna_alt_m != "
            "antenna_alt_m or abs(antenna_alt_m) > 10000"
        ).fetchone()
        assert bad_targets == bad_status == 0
        (stored,) = db.execute("select count(*) from targets").fetchone()
        assert stored > 100  # the rest of the stream is recorded as ever
        told = [d for (d,) in db.execute("select detail from events where kind = 'link.invalid'")]
        assert len(told) == 3 and "points[1].lat is inf" in told[0]
    assert "invalid values" in names(records, "alarm")
