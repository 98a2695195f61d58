"""``deckhand survey`` as an operator runs it: real processes, a real SQLite file, UDP."""

from __future__ import annotations

import json
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(120)

DECKHAND = [sys.executable, "-m", "gcs.cli"]
OFFSETS = [(2.5, -1.25), (2.5, 1.25), (0.1, -1.2), (0.1, 1.2),
           (-3.0, -1.2), (-3.0, 1.2), (-5.123456789012345, -1.2), (-5.0, 1.2)]  # fmt: skip


def deckhand(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*DECKHAND, *args], capture_output=True, text=True, timeout=timeout)


def csv_text(rows: list[tuple[object, ...]]) -> str:
    return "point,forward_m,right_m\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)


def good_csv(path: Path) -> Path:
    path.write_text(csv_text([(k, f, r) for k, (f, r) in enumerate(OFFSETS, start=1)]))
    return path


def rows(db: Path) -> int:
    with sqlite3.connect(db) as conn:
        (n,) = conn.execute("select count(*) from surveys").fetchone()
    return int(n)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_import_list_and_export_round_trip_exactly(tmp_path: Path) -> None:
    db = tmp_path / "s.sqlite"
    done = deckhand("survey", "--import", str(good_csv(tmp_path / "offsets.csv")), "--db", str(db))
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"survey 1 saved (survey id 1) from {tmp_path / 'offsets.csv'}"
    listed = deckhand("survey", "--list", "--db", str(db))
    assert listed.returncode == 0, listed.stderr
    header, line = listed.stdout.splitlines()
    assert header.split() == ["id", "saved", "(UTC)", "survey", "id", "points", "upload", "source"]
    assert line.split()[0] == "1" and line.split()[3:] == ["1", "8", "-", "imported", "from",
                                                           "offsets.csv"]  # fmt: skip
    out_csv, out_json = tmp_path / "back.csv", tmp_path / "back.json"
    assert (
        deckhand("survey", "--export", "1", "--out", str(out_csv), "--db", str(db)).returncode == 0
    )
    done = deckhand("survey", "--export", "latest", "--out", str(out_json), "--db", str(db))
    assert done.returncode == 0, done.stderr
    back = [tuple(map(float, ln.split(",")[1:])) for ln in out_csv.read_text().splitlines()[1:]]
    assert back == OFFSETS  # exactly: every digit survives the database and the file
    items = json.loads(out_json.read_text())
    assert [it["point"] for it in items] == list(range(1, 9))
    assert [(it["forward_m"], it["right_m"]) for it in items] == OFFSETS
    # The exported files import again to the same offsets, and export to the same bytes.
    assert deckhand("survey", "--import", str(out_json), "--db", str(db)).returncode == 0
    again = tmp_path / "again.csv"
    assert deckhand("survey", "--export", "2", "--out", str(again), "--db", str(db)).returncode == 0
    assert again.read_bytes() == out_csv.read_bytes()


BAD = {
    "header": ("point,fwd,right\n1,0,0\n", "the header must be point,forward_m,right_m"),
    "text": (csv_text([(1, "abc", 0)]), "row 2: forward_m 'abc' is not a number"),
    "nan": (csv_text([(k, "nan" if k == 3 else 1.0 * k, 0) for k in range(1, 9)]),
            "row 4: forward_m 'nan' is not finite"),
    "seven": (csv_text([(k, float(k), 0.0) for k in range(1, 8)]), "missing 8"),
    "twice": (csv_text([(k if k < 8 else 2, float(k), 0.0) for k in range(1, 9)]),
              "row 9: point 2 given twice"),
    "point": (csv_text([(k if k < 8 else 9, float(k), 0.0) for k in range(1, 9)]),
              "row 9: point must be 1 to 8, got '9'"),
    "far": (csv_text([(k, 500.0 if k == 8 else float(k), 0.0) for k in range(1, 9)]),
            "point 8: 499.0 m from point 1"),
    "fields": ("point,forward_m,right_m\n1,2\n", "row 2: expected 3 fields, got 2"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_file_is_one_line_exit_2_and_nothing_written(tmp_path: Path, case: str) -> None:
    db = tmp_path / "s.sqlite"
    assert (
        deckhand(
            "survey", "--import", str(good_csv(tmp_path / "ok.csv")), "--db", str(db)
        ).returncode
        == 0
    )
    text, why = BAD[case]
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    done = deckhand("survey", "--import", str(bad), "--db", str(db))
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("deckhand survey: error: ")
    assert why in done.stderr, done.stderr
    assert rows(db) == 1  # the good survey, nothing more
    fresh = tmp_path / "fresh.sqlite"
    assert deckhand("survey", "--import", str(bad), "--db", str(fresh)).returncode == 2
    assert not fresh.exists()  # checked before any database is opened


def test_upload_to_the_simulated_platform_is_acked(tmp_path: Path) -> None:
    db = tmp_path / "s.sqlite"
    assert (
        deckhand(
            "survey", "--import", str(good_csv(tmp_path / "o.csv")), "--db", str(db)
        ).returncode
        == 0
    )
    port = free_udp_port()
    sim = subprocess.Popen(
        [*DECKHAND, "sim", "platform", "--gs", f"udpout:127.0.0.1:{port}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        done = deckhand("survey", "--upload", "--platform", f"udp:127.0.0.1:{port}",
                        "--timeout", "30", "--db", str(db))  # fmt: skip
    finally:
        sim.terminate()
        sim.wait(10)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("survey 1 (survey id 1) uploaded: ACK, ")
    listed = deckhand("survey", "--list", "--db", str(db)).stdout.splitlines()[1]
    assert listed.split()[5] == "acked"


def test_upload_that_no_platform_answers_is_one_line_and_exit_1(tmp_path: Path) -> None:
    db = tmp_path / "s.sqlite"
    assert (
        deckhand(
            "survey", "--import", str(good_csv(tmp_path / "o.csv")), "--db", str(db)
        ).returncode
        == 0
    )
    nobody = f"udpout:127.0.0.1:{free_udp_port()}"
    done = deckhand("survey", "--upload", "1", "--platform", nobody, "--timeout", "2",
                    "--db", str(db))  # fmt: skip
    assert done.returncode == 1 and done.stderr.count("\n") == 1
    assert done.stderr.startswith("deckhand survey: error: the platform did not acknowledge "
                                  "survey 1 within 2 s")  # fmt: skip
