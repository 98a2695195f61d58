"""The four-bucket mission, a platform that stops dead, and SIGTERM to the bridge mid-flight, on
ArduPilot's own heli SITL.

The production path: ``deckhand bridge`` and ``deckhand sim platform`` as subprocesses at the
SITL's ``--speedup`` (``sim_vehicle.sitl.flight``), the rig's defaults (hook 1 m, antenna
0.6 m above the deck, 0.05 s fix latency: the simulators'). The test listens on the SITL's
SERIAL1 (``Watch``): SIMSTATE is the simulator's true position, HEARTBEAT its mode. The SITL's
gripper grabs whatever is under it, so the cargo rules are the test's: each DO_GRIPPER, at the
moment the bridge sent it, is judged on the truth (``sim_vehicle.sitl.truth.judge``: the hook
within 0.25 m of the platform's true point, replayed from its seed; for a grab also within
0.2 m of the handle's height and under 0.3 m/s against the deck). SIGTERM to the bridge in
flight: it commands its ``--fault-action`` (hold: BRAKE, the default; land: LAND), waits for the
SITL's COMMAND_ACK and mode, and exits 0; the SITL goes on in that mode without it.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest
from bridge_run import acks, records
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.demo.tracking import tracking_figures
from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.sitl.flight import DEMO_SETUP, Flight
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
GUIDED, LAND, BRAKE = 4, 9, 17  # ArduCopter's custom modes
ARMED = 128  # MAV_MODE_FLAG_SAFETY_ARMED
OURS = (255, 190)  # the bridge's MAVLink identity (PilotConfig)
GEO = PlatformSim().geometry
HOOK_M = 1.0
TRANSIT_REL_M = GEO.deck_height_m + 4.0 + HOOK_M  # above home: the deck, 4 m, the hook


@contextlib.contextmanager
def flying(
    sitl: Callable[..., Sitl], tmp_path: Path, bridge_args: Sequence[str] = DEMO_SETUP
) -> Iterator[tuple[Sitl, Flight, Watch]]:
    """A fresh SITL, the bridge and the platform flying it, and a Watch on its SERIAL1."""
    s = sitl(speedup=SPEEDUP)
    f = Flight(tmp_path / "flight", Case(), SPEEDUP, s.url, bridge_args)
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


@pytest.fixture
def flight(sitl: Callable[..., Sitl], tmp_path: Path) -> Iterator[tuple[Sitl, Flight, Watch]]:
    with flying(sitl, tmp_path) as run:
        yield run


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


def sim_apart_m(a: Any, b: Any) -> float:
    """How far apart two SIMSTATEs are, sideways (flat earth: fine over metres)."""
    north = (a.lat - b.lat) * 0.0111  # 1e-7 deg is 1.11 cm
    east = (a.lng - b.lng) * 0.0111 * math.cos(math.radians(a.lat / 1e7))
    return math.hypot(north, east)


def settled(w: Watch, window_s: float, within_m: float) -> bool:
    """The SITL's true position has stayed within ``within_m`` for the last ``window_s``."""
    truth = [(t, m) for t, k, m in w.heard if k == "SIMSTATE"]
    if not truth or truth[-1][0] - truth[0][0] < window_s:
        return False
    recent = [m for t, m in truth if t >= truth[-1][0] - window_s]
    return max(sim_apart_m(m, recent[-1]) for m in recent) < within_m


@pytest.mark.parametrize(
    ("action", "mode", "command"),
    [("hold", BRAKE, mavlink.MAV_CMD_DO_SET_MODE), ("land", LAND, mavlink.MAV_CMD_NAV_LAND)],
)
def test_sigterm_mid_flight_ends_in_the_safe_action_acknowledged_on_the_sitl(
    sitl: Callable[..., Sitl], tmp_path: Path, action: str, mode: int, command: int
) -> None:
    """SIGTERM once the helicopter is up at transit height: the bridge commands its
    ``--fault-action``, logs the SITL's acceptance and mode, and exits 0; the SITL's heartbeat
    shows the mode after the bridge has gone. Hold: BRAKE, armed, settling in the air near
    where it was; land: LAND, down and disarmed."""
    args = (*DEMO_SETUP, "--fault-action", action)
    with flying(sitl, tmp_path, args) as (_s, f, watch):
        up = watch.wait_for(lambda w: rel_alt_m(w) > TRANSIT_REL_M - 0.5, 150.0 / SPEEDUP)
        assert up, f"never took off: {records(f.db, 'state')[-10:]}"
        deadline = time.monotonic() + 60.0 / SPEEDUP + 10.0
        while "transit" not in [n for k, n, _ in records(f.db, "state")]:  # on its way
            f.check_alive()
            assert time.monotonic() < deadline, records(f.db, "state")[-5:]
            time.sleep(0.2)
        assert f.bridge is not None
        at_signal = watch.latest("SIMSTATE")
        signalled = time.monotonic()
        f.bridge.send_signal(signal.SIGTERM)
        code = f.bridge.wait(timeout=60)
        exit_s = time.monotonic() - signalled
        log = f.log()
        assert code == 0, log[-3000:]
        name = {BRAKE: "BRAKE", LAND: "LAND"}[mode]
        assert f"deckhand bridge: {action}: the helicopter reports {name}\n" in log, log[-3000:]
        safe = [d for k, n, d in records(f.db, "alarm") if n == "safe state"]
        assert safe == [f"{action}: bridge stopped by a signal"], safe
        answered = acks(f.db, command)
        assert answered, log[-3000:]
        last = answered[-1]
        assert (last["target_system"], last["target_component"]) == OURS, last
        assert last["result"] == mavlink.MAV_RESULT_ACCEPTED, last
        gone = time.monotonic()  # the bridge has exited: what follows is the SITL's own doing

        def beat_since(w: Watch, ok: Callable[[Any], bool]) -> bool:
            return any(t > gone and k == "HEARTBEAT" and ok(m) for t, k, m in w.heard)

        in_mode = watch.wait_for(lambda w: beat_since(w, lambda m: m.custom_mode == mode), 20.0)
        assert in_mode, watch.latest("HEARTBEAT")
        if action == "hold":  # in the air, settled within 0.3 m for 2 s (simulated) of truth
            still = watch.wait_for(lambda w: settled(w, 2.0 / SPEEDUP, 0.3), 60.0 / SPEEDUP + 10)
            hb, end = watch.latest("HEARTBEAT"), watch.latest("SIMSTATE")
            assert still, sim_apart_m(at_signal, end)
            assert hb.custom_mode == BRAKE and hb.base_mode & ARMED, hb
            assert rel_alt_m(watch) > TRANSIT_REL_M - 2.0, rel_alt_m(watch)
        else:  # down and disarmed, still in LAND
            down = watch.wait_for(
                lambda w: beat_since(w, lambda m: not m.base_mode & ARMED), 120.0 / SPEEDUP + 10
            )
            hb, end = watch.latest("HEARTBEAT"), watch.latest("SIMSTATE")
            assert down, (hb, rel_alt_m(watch))
            assert hb.custom_mode == LAND, hb
            assert rel_alt_m(watch) < 1.0, rel_alt_m(watch)
        moved = sim_apart_m(at_signal, end)
        said = [ln for ln in log.splitlines() if ln.startswith("deckhand bridge: ")]
        print(f"speedup {SPEEDUP:g}, {action}: exit 0 {exit_s:.1f} s after SIGTERM, {said[-2:]}, "
              f"ACK result {last['result']}, settled {time.monotonic() - signalled:.1f} s after "
              f"it, {moved:.2f} m from where the signal found it")  # fmt: skip
        assert moved < 10.0, moved  # not flying away: braked from the transit's speed
