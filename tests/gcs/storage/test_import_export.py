"""Import of a damaged capture, export to CSV / JSON lines / tlog, replay to a live socket."""

from __future__ import annotations

import contextlib
import csv
import json
import math
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import gcs_test_data as data
import pytest
from pymavlink import mavutil
from sqlalchemy import insert, select, text

from bridge.clock import run
from bridge.station.link_spec import LinkSpec
from gcs.cli import main
from gcs.recorder import Recorder
from gcs.storage.db import open_database
from gcs.storage.export import STATUS_COLS, TARGETS_COLS
from gcs.storage.models import Base
from gcs.storage.sessions import summary
from protocol import Decoder, Targets, encode
from protocol.crc import CRC16

LINKS = (LinkSpec("p0", "udp::14600", "platform"), LinkSpec("heli", "udp::14550", "vehicle"))
T0 = 1.8e9


def clean_stream(n: int) -> bytes:
    out = bytearray()
    for k in range(n):
        out += encode(data.targets(k), k % 256)
        if k % 4 == 0:
            out += encode(data.status(k), (k + 1) % 256)
    return bytes(out)


def damage(stream: bytes) -> bytes:
    """A flipped CRC byte, a false magic with a bad length, junk, and a cut-off tail."""
    b = bytearray(stream)
    b[57 * 3 + 40] ^= 0xFF
    b[1000:1000] = b"\xeb\x90\x01\x07junk"
    b[5000:5000] = bytes(range(200))
    return bytes(b[:-20])


def test_a_damaged_capture_imports_with_the_decoders_counts(
    db_url: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    stream = damage(clean_stream(3000))
    path = tmp_path / "capture.bin"
    path.write_bytes(stream)
    assert main(["import", str(path), "--db", db_url]) == 0
    printed = capsys.readouterr().out
    ref = Decoder()
    expected = ref.feed(stream) + ref.finish()
    st = ref.stats
    assert st.crc_errors >= 1 and st.bad_headers >= 1 and st.truncated == 1
    assert f"crc_errors {st.crc_errors}, bad_headers {st.bad_headers}" in printed
    engine = open_database(db_url)
    with engine.connect() as conn:
        s = summary(conn, 1)
        detail = conn.execute(
            text("SELECT detail FROM events WHERE kind = 'import.stats'")
        ).scalar_one()
        times = conn.execute(text("SELECT t_s FROM targets ORDER BY id")).scalars().all()
    engine.dispose()
    detail = json.loads(detail) if isinstance(detail, str) else detail
    assert detail["crc_errors"] == st.crc_errors and detail["bad_headers"] == st.bad_headers
    assert detail["truncated"] == st.truncated and detail["bytes_discarded"] == st.bytes_discarded
    assert (
        s.counts["targets"]
        == st.messages["TARGETS"]
        == sum(isinstance(m, Targets) for m in expected)
    )
    assert s.counts["statuses"] == st.messages["STATUS"]
    assert times == sorted(times) and s.source == "import"
    assert b"".join(_raw(db_url, 1)) == stream


def forged(msg_id: int, seq: int, payload: bytes) -> bytes:
    """A frame around any payload with a valid CRC: what a forger or a broken sender makes."""
    body = bytes((msg_id, seq, len(payload))) + payload
    return b"\xeb\x90" + body + struct.pack("<H", CRC16(body))


def test_an_import_leaves_values_the_receiver_refuses_out_of_the_typed_tables(
    db_url: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An infinite lat1, a NaN altitude, an ACK result of 9: raw bytes kept, no rows, counted."""
    first, rest = clean_stream(100), clean_stream(200)[len(clean_stream(100)) :]
    inf_lat1 = bytearray(encode(data.targets(7), 0)[5:-2])
    inf_lat1[0:8] = struct.pack("<d", float("inf"))
    nan_alt = bytearray(encode(data.status(8), 0)[5:-2])
    nan_alt[16:20] = struct.pack("<f", float("nan"))
    bad = [forged(1, 90, bytes(inf_lat1)), forged(2, 91, bytes(nan_alt))]
    bad.append(forged(4, 92, bytes([3, 2, 9, 0])))
    stream = first + b"".join(bad) + rest
    path = tmp_path / "capture.bin"
    path.write_bytes(stream)
    assert main(["import", str(path), "--db", db_url]) == 0
    assert "invalid_values 3;" in capsys.readouterr().out
    engine = open_database(db_url)
    with engine.connect() as conn:
        s = summary(conn, 1)
        detail = conn.execute(
            text("SELECT detail FROM events WHERE kind = 'import.stats'")
        ).scalar_one()
        lat1 = conn.execute(text("SELECT lat1_deg FROM targets")).scalars().all()
        alt = conn.execute(text("SELECT antenna_alt_m FROM statuses")).scalars().all()
    engine.dispose()
    detail = json.loads(detail) if isinstance(detail, str) else detail
    assert detail["invalid_values"] == 3
    assert detail["invalid"] == {"TARGETS": 1, "STATUS": 1, "SURVEY": 0, "ACK": 1}
    assert s.counts["targets"] == 200 and s.counts["statuses"] == 50
    assert all(abs(v) <= 90 for v in lat1) and all(v == 12.5 for v in alt)
    assert s.counts["events"] == 1  # import.stats; the refused ACK is no event
    assert b"".join(_raw(db_url, 1)) == stream


def _raw(db_url: str, session: int) -> list[bytes]:
    from gcs.storage.sessions import raw_chunks

    engine = open_database(db_url)
    with engine.connect() as conn:
        out = [d for _, _, d in raw_chunks(conn, session)]
    engine.dispose()
    return out


def record_session(db_url: str, n: int = 300) -> int:
    """A session as the daemon makes it: platform bytes and MAVLink bytes, 20 Hz, decoded."""
    engine = open_database(db_url)
    conn = data.mav()

    async def go() -> int:
        async with Recorder(engine, LINKS, epoch=lambda: T0) as rec:
            dec = Decoder()
            for k in range(n):
                t = T0 + k * 0.05
                raw = encode(data.targets(k), k % 256)
                if k % 4 == 0:
                    raw += encode(data.status(k), k % 256)
                rec.raw("p0", t, raw)
                for m in dec.feed(raw):
                    rec.platform("p0", t, m)
                mav = data.mav_bytes(conn, k)
                rec.raw("heli", t + 0.01, mav)
                for msg in data.parse(mav):
                    rec.vehicle("heli", t + 0.01, msg)
        return rec.session_id

    sid = run(go(), speedup=None)
    engine.dispose()
    return sid


def test_export_csv_and_jsonl_hold_every_platform_message(db_url: str, tmp_path: Path) -> None:
    sid = record_session(db_url)
    out_csv, out_json = tmp_path / "s.csv", tmp_path / "s.jsonl"
    assert (
        main(
            [
                "export",
                "--db",
                db_url,
                "--session",
                str(sid),
                "--format",
                "csv",
                "--out",
                str(out_csv),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "export",
                "--db",
                db_url,
                "--session",
                str(sid),
                "--format",
                "jsonl",
                "--out",
                str(out_json),
            ]
        )
        == 0
    )
    rows = list(csv.DictReader(out_csv.open()))
    assert [r["msg"] for r in rows].count("TARGETS") == 300
    assert [r["msg"] for r in rows].count("STATUS") == 75
    first = next(r for r in rows if r["msg"] == "TARGETS")
    assert float(first["lat1_deg"]) == data.targets(0).points[0][0] and first["hdop"] == ""
    lines = [json.loads(line) for line in out_json.read_text().splitlines()]
    assert len(lines) == 375
    assert [ln["t_s"] for ln in lines] == sorted(ln["t_s"] for ln in lines)
    tgt = [ln for ln in lines if ln["msg"] == "TARGETS"]
    assert tgt[7]["points"] == [list(p) for p in data.targets(7).points]
    sts = [ln for ln in lines if ln["msg"] == "STATUS"]
    assert sts[0]["hdop"] is None and sts[1]["hdop"] == 0.9


def test_export_tlog_reads_back_with_mavutil(db_url: str, tmp_path: Path) -> None:
    sid = record_session(db_url)
    out = tmp_path / "heli.tlog"
    assert (
        main(
            ["export", "--db", db_url, "--session", str(sid), "--format", "tlog", "--out", str(out)]
        )
        == 0
    )
    log = mavutil.mavlink_connection(str(out), dialect="ardupilotmega")
    got = []
    while (msg := log.recv_match()) is not None:
        got.append((msg.get_type(), round(msg._timestamp, 3)))
    expected = [
        (m.get_type(), round(T0 + k * 0.05 + 0.01, 3))
        for k in range(300)
        for m in data.parse(data.mav_bytes(data.mav(), k))
    ]
    assert [g[0] for g in got] == [e[0] for e in expected]
    assert got[-1][1] == pytest.approx(expected[-1][1], abs=1e-3)
    assert got[0][1] == pytest.approx(T0 + 0.01, abs=1e-3)


def test_replay_decodes_to_the_recorded_messages(db_url: str) -> None:
    sid = record_session(db_url, n=200)
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.2)
    port = rx.getsockname()[1]
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gcs.cli",
            "replay",
            "--db",
            db_url,
            "--session",
            str(sid),
            "--speed",
            "20",
            "--out",
            f"p0=udpout:127.0.0.1:{port}",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    got = bytearray()
    deadline = time.monotonic() + 30
    while proc.poll() is None or _pending(rx):
        assert time.monotonic() < deadline, "replay did not finish"
        with contextlib.suppress(TimeoutError):
            got += rx.recv(65536)
    rx.close()
    assert proc.returncode == 0, proc.stderr.read() if proc.stderr else ""
    dec = Decoder()
    replayed = dec.feed(bytes(got)) + dec.finish()
    sent = b"".join(
        encode(data.targets(k), k % 256) + (encode(data.status(k), k % 256) if k % 4 == 0 else b"")
        for k in range(200)
    )
    ref = Decoder()
    expected = ref.feed(sent)
    assert len(expected) == 250
    assert replayed == expected
    assert dec.stats.crc_errors == 0 and dec.stats.bytes_discarded == 0


def _pending(sock: socket.socket) -> bool:
    sock.setblocking(False)
    try:
        return bool(sock.recv(1, socket.MSG_PEEK))
    except BlockingIOError:
        return False
    finally:
        sock.settimeout(0.2)


def insert_non_finite(db_url: str, sid: int) -> list[float]:
    """A TARGETS and a STATUS row with non-finite values, written straight into the tables (as
    a daemon before the input checks stored them). SQLite keeps infinities but not NaN."""
    pg = db_url.startswith("postgresql")
    bad = [math.nan, math.inf, -math.inf] if pg else [math.inf, -math.inf, math.inf]
    t = T0 + 100.0
    engine = open_database(db_url)
    cols = {c: 1.0 for c in TARGETS_COLS if c != "seq"}
    cols |= {"lat1_deg": bad[0], "lon1_deg": bad[1], "heading_deg": bad[2]}
    status = {c: 0 for c in STATUS_COLS} | {"antenna_alt_m": bad[0], "hdop": bad[1]}
    with engine.begin() as conn:
        t_tbl, s_tbl = (Base.metadata.tables[n] for n in ("targets", "statuses"))
        conn.execute(insert(t_tbl), {"session_id": sid, "link": "p0", "t_s": t, "seq": 1, **cols})
        conn.execute(insert(s_tbl), {"session_id": sid, "link": "p0", "t_s": t, "seq": 2, **status})
        stored = conn.execute(select(t_tbl.c.lat1_deg).where(t_tbl.c.t_s == t)).scalar_one()
    engine.dispose()
    assert not math.isfinite(stored)  # the database really holds it
    return bad


def _strict(text: str) -> object:
    def refuse(name: str) -> object:
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_export_writes_null_and_empty_fields_for_non_finite_values(
    db_url: str, tmp_path: Path
) -> None:
    sid = record_session(db_url, n=20)
    insert_non_finite(db_url, sid)
    out_json, out_csv = tmp_path / "s.jsonl", tmp_path / "s.csv"
    for fmt, out in (("jsonl", out_json), ("csv", out_csv)):
        args = ["export", "--db", db_url, "--session", str(sid), "--format", fmt]
        assert main([*args, "--out", str(out)]) == 0
    lines = [_strict(line) for line in out_json.read_text().splitlines()]
    assert len(lines) == 20 + 5 + 2
    tgt, sts = lines[-2], lines[-1]
    assert isinstance(tgt, dict) and isinstance(sts, dict)
    assert tgt["msg"] == "TARGETS" and tgt["points"][0] == [None, None]
    assert tgt["heading"] is None and tgt["v_north"] == 1.0
    assert sts["msg"] == "STATUS" and sts["antenna"][2] is None and sts["hdop"] is None
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 27
    last_t, last_s = rows[-2], rows[-1]
    assert (last_t["lat1_deg"], last_t["lon1_deg"], last_t["heading_deg"]) == ("", "", "")
    assert last_t["lat2_deg"] == "1.0"
    assert (last_s["antenna_alt_m"], last_s["hdop"], last_s["fix_type"]) == ("", "", "0")
    assert all("nan" not in v.lower() and "inf" not in v.lower() for r in rows for v in r.values())
