"""``deckhand bridge`` on real loopback UDP against both simulators as separate processes.

Everything runs at real time (three processes cannot share a virtual clock), so the test
follows the mission from the preflight through the take-off and onto the first leg (about
10-20 s), then stops the bridge with SIGTERM and reads what it recorded.
"""

from __future__ import annotations

import json
import signal
import socket
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest

from gcs.storage.db import open_database
from gcs.storage.models_vehicle import SurveyPointRow, SurveyRow
from sim_vehicle.platform.world import PlatformSim

pytestmark = pytest.mark.timeout(90)
SURVEY_ID = 3


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def seed_survey(url: str) -> None:
    """A saved survey with the simulated platform's true offsets (what a perfect survey finds)."""
    from sqlalchemy import insert

    offsets = PlatformSim().geometry.survey_offsets()
    engine = open_database(url)
    with engine.begin() as conn:
        row = conn.execute(insert(SurveyRow).values(
            version=1, survey_id=SURVEY_ID, created_at_s=time.time(), heading0_deg=0.0,
            ref_lat_deg=0.0, ref_lon_deg=0.0, ref_alt_m=0.0, ref_spread_m=0.0, ref_n_fixes=1,
        ))  # fmt: skip
        key = row.inserted_primary_key
        assert key is not None
        conn.execute(insert(SurveyPointRow), [
            {"survey_row_id": key[0], "point": i, "lat_deg": 0.0, "lon_deg": 0.0, "alt_m": 0.0,
             "spread_m": 0.0, "n_fixes": 1, "forward_m": f, "right_m": r}
            for i, (f, r) in enumerate(offsets, start=1)
        ])  # fmt: skip
    engine.dispose()


def states(db: Path) -> list[str]:
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "select detail from events where kind = 'mission.state' order by id"
        ).fetchall()
    return [json.loads(d)["name"] for (d,) in rows]


def test_bridge_flies_the_mission_between_the_simulators(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[str]]
) -> None:
    db = tmp_path / "bridge.sqlite"
    url = f"sqlite:///{db}"
    seed_survey(url)
    pport, vport = free_udp_port(), free_udp_port()
    sim = PlatformSim()
    lat, lon = sim.latlon(*sim.takeoff_ne_m)
    home = f"{lat},{lon},{sim.geometry.ground_alt_m}"
    cli = [python_exe, "-m", "gcs.cli"]
    bridge = subprocess.Popen(
        [
            *cli,
            "bridge",
            "--platform",
            f"udp:127.0.0.1:{pport}",
            "--vehicle",
            f"udp:127.0.0.1:{vport}",
            "--mode",
            "guided",
            "--db",
            url,
            "--start",
            "--hook-length",
            "1.0",
            "--antenna-above-deck",
            "0.6",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    procs.append(bridge)
    time.sleep(0.5)  # let the bridge bind its ports before the simulators send
    procs.append(subprocess.Popen(
        [*cli, "sim", "platform", "--gs", f"udpout:127.0.0.1:{pport}"],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip
    procs.append(subprocess.Popen(
        [*cli, "sim", "heli", "--mavlink", f"udpout:127.0.0.1:{vport}", "--home", home,
         "--param", "SIM_GPS_DELAY=1", "--param", "H_RSC_RUNUP_TIME=2"],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip
    deadline = time.monotonic() + 60
    while "transit" not in states(db) and time.monotonic() < deadline:
        assert bridge.poll() is None, bridge.communicate()[1]
        time.sleep(0.5)
    bridge.send_signal(signal.SIGTERM)
    _, err = bridge.communicate(timeout=20)
    assert bridge.returncode == 0, err
    seen = states(db)
    assert seen[:6] == ["preflight", "set_guided", "arming", "interlock", "runup", "takeoff"], seen
    assert "transit" in seen
    with sqlite3.connect(db) as conn:
        kinds = dict(conn.execute("select kind, count(*) from events group by kind").fetchall())
        (source,) = conn.execute("select source from sessions").fetchone()
        (sps,) = conn.execute(
            "select count(*) from raw_chunks where outgoing = 1 and link = 'vehicle'"
        ).fetchone()
    assert kinds.get("mission.operator") == 1  # the --start
    assert kinds.get("mission.info", 0) >= 1
    assert source == "bridge"
    assert sps > 20  # heartbeats, commands and set-points went out on the vehicle link
    assert "mission state transit" in err or "transit" in err
