"""A fresh ArduPilot heli SITL armed and taken off unaided, on the production path.

``deckhand bridge`` and ``deckhand sim platform`` run as subprocesses with the SITL's
``--speedup``; the bridge connects to SERIAL0 and must lower the interlock, wait out the
pre-arm checks (10 s of "Accels inconsistent", the EKF's ~40 s for GPS), switch to GUIDED, arm,
raise the interlock, wait the rotor run-up it reads from the vehicle and take off. The test
reads the altitude from the SITL's own telemetry on SERIAL1, not from the bridge.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from bridge_run import free_udp_port, seed_survey
from pymavlink import mavutil

from sim_vehicle.platform.world import PlatformSim

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(300)]
#: The SITL's, the bridge's and the platform's --speedup (DECKHAND_SITL_SPEEDUP to measure).
SPEEDUP = float(os.environ.get("DECKHAND_SITL_SPEEDUP", "5"))
#: Sim seconds the SITL may take from its first connection to the take-off altitude: the EKF
#: uses GPS after about 42 s, then GUIDED, arming, 10 s of run-up (+2 s margin), the climb.
TAKEOFF_WITHIN_S = 150.0


def mission_records(db: Path, kind: str) -> list[dict[str, str]]:
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "select detail from events where kind = ? order by id", (f"mission.{kind}",)
        ).fetchall()
    return [json.loads(d) for (d,) in rows]


def watch(url: str) -> mavutil.mavfile:
    """A second ground station on SERIAL1 (system 250), streaming positions to the test."""
    m = mavutil.mavlink_connection(url, source_system=250, source_component=190)
    m.wait_heartbeat(timeout=30)
    m.mav.request_data_stream_send(
        m.target_system, m.target_component, mavutil.mavlink.MAV_DATA_STREAM_POSITION, 10, 1
    )
    return m


def climb_to(
    m: mavutil.mavfile, rel_alt_m: float, sim_s: float, alive: Callable[[], None]
) -> tuple[float, float]:
    """Read GLOBAL_POSITION_INT until the height above home reaches ``rel_alt_m``; returns the
    best height and the speed-up the SITL kept (its boot clock against the wall clock)."""
    best, first, last = -1e9, None, None
    deadline = time.monotonic() + sim_s / SPEEDUP
    while time.monotonic() < deadline:
        alive()
        msg = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1.0)
        if msg is None:
            continue
        last = (time.monotonic(), msg.time_boot_ms / 1000.0)
        first = first or last
        best = max(best, msg.relative_alt / 1000.0)
        if best >= rel_alt_m:
            break
    kept = 0.0
    if first and last and last[0] > first[0]:
        kept = (last[1] - first[1]) / (last[0] - first[0])
    return best, kept


def timeline(db: Path) -> str:
    """The mission's states, alarms and notes, in seconds of the bridge's clock."""
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "select t_s, kind, detail from events where kind like 'mission.%' order by id"
        ).fetchall()
    t0 = rows[0][0] if rows else 0.0
    return "\n".join(
        f"{t - t0:7.1f} {k[8:]:6} {json.loads(d)['name']}: {json.loads(d).get('detail', '')}"
        for t, k, d in rows
        if "preflight waiting" not in d
    )


def test_a_fresh_sitl_is_armed_and_taken_off_unaided(
    sitl: Callable[..., object], tmp_path: Path, procs: list[subprocess.Popen[str]]
) -> None:
    s = sitl(speedup=SPEEDUP)
    db = tmp_path / "bridge.sqlite"
    url = f"sqlite:///{db}"
    seed_survey(url)
    pport = free_udp_port()
    cli = [sys.executable, "-m", "gcs.cli"]
    speed = ("--speedup", f"{SPEEDUP:g}")
    bridge = subprocess.Popen(
        [*cli, "bridge", "--platform", f"udp:127.0.0.1:{pport}", "--vehicle", s.url,  # type: ignore[attr-defined]
         "--mode", "guided", "--db", url, "--start", "--hook-length", "1.0",
         "--antenna-above-deck", "0.6", *speed],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    procs.append(bridge)
    procs.append(subprocess.Popen(
        [*cli, "sim", "platform", "--gs", f"udpout:127.0.0.1:{pport}", *speed],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip

    def alive() -> None:
        assert bridge.poll() is None, bridge.communicate()[1][-3000:]

    s.await_serial1()  # type: ignore[attr-defined]
    m = watch(s.watch_url)  # type: ignore[attr-defined]
    geo = PlatformSim().geometry
    target = geo.deck_height_m + 4.0 + 1.0  # the deck, transit height 4 m, a 1 m hook
    reached, kept = climb_to(m, target - 0.5, TAKEOFF_WITHIN_S, alive)
    m.close()
    bridge.send_signal(signal.SIGTERM)
    _, err = bridge.communicate(timeout=30)
    said = [line for line in err.splitlines() if "mission" in line]
    print(f"speedup {SPEEDUP:g}: the SITL kept {kept:.2f}x\n{timeline(db)}")  # for -s
    assert reached >= target - 0.5, "\n".join(said[-30:])
    seen = [r["name"] for r in mission_records(db, "state")]
    assert seen[:7] == [
        "preflight", "set_guided", "arming", "interlock", "runup", "takeoff", "climb_out",
    ], seen  # fmt: skip
    alarms = [(r["name"], r.get("detail", "")) for r in mission_records(db, "alarm")]
    assert not [a for a in alarms if a[0] == "mission failed"], alarms
    infos = {r["name"]: r.get("detail", "") for r in mission_records(db, "info")}
    assert infos.get("run-up") == "H_RSC_RUNUP_TIME 10 s + 2 s margin", infos
    assert "motor interlock low" in infos
