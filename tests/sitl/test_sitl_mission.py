"""The four-bucket mission, and a platform that stops dead, on ArduPilot's own heli SITL.

The production path: ``deckhand bridge`` and ``deckhand sim platform`` as subprocesses at the
SITL's ``--speedup`` (``sim_vehicle.sitl.flight``), the rig's defaults (hook 1 m, antenna
0.6 m above the deck, 0.05 s fix latency: the simulators'). The test listens on the SITL's
SERIAL1 (``Watch``): SIMSTATE is the simulator's true position, HEARTBEAT its mode. The SITL's
gripper grabs whatever is under it, so the cargo rules are the test's: each DO_GRIPPER, at the
moment the bridge sent it, is judged on the truth (``sim_vehicle.sitl.truth.judge``: the hook
within 0.25 m of the platform's true point, replayed from its seed; for a grab also within
0.2 m of the handle's height and under 0.3 m/s against the deck).
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from gcs.demo.tracking import tracking_figures
from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.sitl.flight import Flight
from sim_vehicle.sitl.launch import Sitl
from sim_vehicle.sitl.truth import Case, judge
from sim_vehicle.sitl.watch import Watch

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(900)]
#: The SITL's, the bridge's and the platform's --speedup (DECKHAND_SITL_SPEEDUP to change):
#: 5 behaves as 1 on an idle machine (docs/simulation.md), but a whole mission at 5 stalled the
#: bridge on this busy one (the jump gate then holds, as for a real stall): 3 leaves room.
SPEEDUP = float(os.environ.get("DECKHAND_SITL_SPEEDUP", "3"))
#: Simulated seconds the whole mission may take: ~55 s to take off, ~90 s a bucket.
MISSION_S = 900.0
GUIDED = 4  # ArduCopter's custom mode
GEO = PlatformSim().geometry
HOOK_M = 1.0
TRANSIT_REL_M = GEO.deck_height_m + 4.0 + HOOK_M  # above home: the deck, 4 m, the hook


@pytest.fixture
def flight(sitl: Callable[..., Sitl], tmp_path: Path) -> Iterator[tuple[Sitl, Flight, Watch]]:
    s = sitl(speedup=SPEEDUP)
    f = Flight(tmp_path / "flight", Case(), SPEEDUP, s.url)
    f.start()
    watch: Watch | None = None
    try:
        s.await_serial1()
        watch = Watch(s.watch_url)
        yield s, f, watch
    finally:
        if watch is not None:
            watch.close()
        f.stop()


def records(db: Path, *kinds: str) -> list[tuple[str, str, str]]:
    """(kind, name, detail) of the mission's records of ``kinds``, in order."""
    marks = ",".join("?" * len(kinds))
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            f"select kind, detail from events where kind in ({marks}) order by id",
            [f"mission.{k}" for k in kinds],
        ).fetchall()
    return [(k[8:], json.loads(d)["name"], json.loads(d).get("detail", "")) for k, d in rows]


def rel_alt_m(w: Watch) -> float:
    m = w.latest("GLOBAL_POSITION_INT")
    return -1e9 if m is None else float(m.relative_alt) / 1000.0


def test_the_four_buckets_are_delivered_on_the_sitl_each_gripper_on_its_point(
    flight: tuple[Sitl, Flight, Watch],
) -> None:
    s, f, watch = flight
    deadline = time.monotonic() + MISSION_S / SPEEDUP
    while f.bridge is not None and f.bridge.poll() is None:  # it exits once done and disarmed
        assert time.monotonic() < deadline, f.log()[-3000:]
        time.sleep(0.5)
    flown = judge(f.db, watch.close(), f.case, s.home, HOOK_M)
    said = records(f.db, "state", "alarm", "info")
    print(
        f"speedup {SPEEDUP:g}, {f.case.label()}: low phases {tracking_figures(flown.low_errors_m)}"
    )
    for c in flown.checks:
        print(
            f"  {c.action:7} bucket {c.bucket} point {c.point} at {c.t_s:6.1f} s: "
            f"{c.distance_m:.3f} m, {c.height_m:+.3f} m, {c.rel_speed_m_s:.2f} m/s"
        )
    assert f.bridge is not None and f.bridge.returncode == 0, f.log()[-3000:]
    assert [n for k, n, _ in said if k == "state"][-1] == "done", said[-20:]
    assert flown.delivered == 4, said
    grabs = [c.point for c in flown.checks if c.action == "grab"]
    releases = [c.point for c in flown.checks if c.action == "release"]
    assert sorted(set(grabs)) == [1, 2, 3, 4] and sorted(set(releases)) == [5, 6, 7, 8]
    assert all(c.ok for c in flown.checks), [c for c in flown.checks if not c.ok]


def test_a_platform_stopping_mid_descent_ends_in_a_hold_on_the_sitl(
    flight: tuple[Sitl, Flight, Watch],
) -> None:
    _s, f, watch = flight
    up = watch.wait_for(lambda w: rel_alt_m(w) > TRANSIT_REL_M - 0.5, 150.0 / SPEEDUP)
    assert up, f"never took off: {records(f.db, 'state')[-10:]}"
    descending = watch.wait_for(lambda w: rel_alt_m(w) < TRANSIT_REL_M - 1.5, 400.0 / SPEEDUP)
    assert descending, f"never descended: {records(f.db, 'state')[-10:]}"
    f.stop_platform()
    stopped = time.monotonic()

    def held() -> bool:
        return any(n == "hold" for k, n, _ in records(f.db, "state")[-3:] if k == "state")

    while not held():
        f.check_alive()
        assert time.monotonic() - stopped < 60.0 / SPEEDUP + 10.0, records(f.db, "state")[-5:]
        time.sleep(0.2)
    # The hold: the SITL still in GUIDED, armed, back at transit height, and staying put.
    assert watch.wait_for(lambda w: rel_alt_m(w) > TRANSIT_REL_M - 0.5, 20.0 / SPEEDUP + 5.0)
    hb = watch.latest("HEARTBEAT")
    assert hb.custom_mode == GUIDED and hb.base_mode & 128, hb
    first = watch.latest("SIMSTATE")
    time.sleep(5.0 / SPEEDUP)
    last = watch.latest("SIMSTATE")
    moved_m = 0.0111 * ((first.lat - last.lat) ** 2 + (first.lng - last.lng) ** 2) ** 0.5
    assert moved_m < 0.5, moved_m  # 1e-7 deg of latitude is 1.11 cm
    after = [(k, n) for k, n, _ in records(f.db, "state", "alarm")]
    start = max(i for i, (k, n) in enumerate(after) if n == "descend")
    tail = after[start + 1 :]
    print(f"speedup {SPEEDUP:g}: after the last descent: {tail[:6]}")  # for -s
    assert tail[:4] == [
        ("alarm", "targets stale"),
        ("state", "align"),
        ("alarm", "targets missing"),
        ("state", "hold"),
    ], tail
