"""PX4's own failsafes as the bridge sets them, on real PX4 (SITL with SIH), on the production path.

``deckhand bridge --flavor px4`` and ``deckhand sim platform`` as subprocesses (``BridgeRun``),
PX4 on its offboard link. What PX4 holds is read from PX4 itself (``px4-param show`` in its own
shell), what it does from its HEARTBEAT and STATUSTEXT on the offboard port once the bridge has
gone (``Px4Listener``) and from SIH's ground truth.

- The preflight sets COM_OF_LOSS_T and COM_OBL_RC_ACT (``px4_offboard_loss_s``,
  ``px4_offboard_loss_action``) through either backend, and PX4 holds them before arming.
- OFFBOARD lost in flight: the bridge killed (SIGKILL: no hand-over, the set-points simply
  stop) on the first leg; PX4 leaves OFFBOARD for the action the preflight set, hold (the
  default: AUTO.LOITER, hovering near where it left OFFBOARD) or land (AUTO.LAND, down there
  and disarmed).
- The ground station lost in flight: the bridge frozen (SIGSTOP: its HEARTBEATs stop, and its
  set-points with them) on the first leg, COM_OF_LOSS_T set longer than COM_DL_LOSS_T so the
  data-link failsafe is the one judged; PX4 (its own shell: ``vehicle_status``,
  ``failsafe_flags``, its console) calls the GCS lost, not the offboard signal, and runs
  NAV_DLL_ACT as the preflight set it (land), not the offboard action (hold).
- SIGTERM to the bridge in flight (``--fault-action``, hold by default): the bridge commands
  the action itself (DO_SET_MODE to AUTO.LOITER, or NAV_LAND), waits for PX4's COMMAND_ACK
  (through pymavlink; MAVSDK keeps the acknowledgements to itself) and mode and exits 0; PX4
  goes on in that mode after the bridge has gone.
"""

from __future__ import annotations

import math
import re
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from bridge_run import BridgeRun, acks
from px4_sitl import Px4Sitl, Truth, UdpReader, platform_takeoff_point
from pymavlink.dialects.v20 import development as dialect

from bridge.modes import flavor_mode_name
from protocol.geodesy import flat_earth_offset

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(240)]

PYMAVLINK = ("--backend", "pymavlink", "--mode", "offboard")
BACKENDS = {"pymavlink": PYMAVLINK, "mavsdk": ("--backend", "mavsdk", "--mode", "offboard")}
LOSS_LAND = ("--set", "px4_offboard_loss_s=0.8", "--set", "px4_offboard_loss_action=land")
DL_RETURN = ("--set", "px4_datalink_loss_s=7", "--set", "px4_datalink_loss_action=return")
FAILSAFES = ("COM_OF_LOSS_T", "COM_OBL_RC_ACT", "COM_DL_LOSS_T", "NAV_DLL_ACT")
HOME_ALT_M = platform_takeoff_point()[2]
ARMED = 128  # MAV_MODE_FLAG_SAFETY_ARMED
OURS = (255, 190)  # the bridge's MAVLink identity (PilotConfig)


def await_state(run: BridgeRun, state: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while state not in run.states():
        assert run.alive(), run.err()[-3000:]
        assert time.monotonic() < deadline, (state, run.states(), run.err()[-3000:])
        time.sleep(0.5)


def px4_param(px4: Px4Sitl, name: str) -> float:
    """The value PX4 holds, from its own shell (``param show NAME``: ``x + NAME [i,j] : V``)."""
    out = px4.run("param", "show", "-a", name)  # -a: also before its module runs
    found = re.search(rf"{name}\s*\[[^]]*\]\s*:\s*(-?[0-9.]+)", out)
    assert found is not None, out
    return float(found.group(1))


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_preflight_sets_px4s_offboard_and_datalink_loss_failsafes_before_arming(
    px4: Px4Sitl, tmp_path: Path, backend: str
) -> None:
    """Not PX4's defaults (1 s, 0; 10 s, 0): 0.8 s and land (4), 7 s and return (2), held by
    PX4 when the mission arms."""
    assert [px4_param(px4, n) for n in FAILSAFES] == [1.0, 0.0, 10.0, 0.0]  # PX4's defaults
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS[backend], *LOSS_LAND, *DL_RETURN)
    try:
        await_state(run, "arming", 120)
        held = [px4_param(px4, n) for n in FAILSAFES]
    finally:
        run.stop()
    assert held == [pytest.approx(0.8), 4.0, 7.0, 2.0], held
    said = run.events("mission.info")
    assert ("PX4 failsafes: COM_OF_LOSS_T 0.8 s, COM_OBL_RC_ACT 4 (land), "
            "COM_DL_LOSS_T 7 s, NAV_DLL_ACT 2 (return)") in said, said  # fmt: skip
    states = run.states()
    assert states.index("arming") == states.index("preflight") + 1, states


@dataclass(frozen=True, slots=True)
class Beat:
    """One HEARTBEAT from PX4: when it arrived (monotonic), its mode by PX4's name, armed."""

    t: float
    mode: str
    armed: bool


class Px4Listener(UdpReader):
    """PX4's HEARTBEATs and STATUSTEXTs on its offboard port (where the bridge listened), read
    on a thread: PX4 goes on sending there whoever listens."""

    def __init__(self, px4: Px4Sitl) -> None:
        self.sysid = px4.sysid
        self.beats: list[Beat] = []
        self.texts: list[tuple[float, str]] = []
        super().__init__(px4.offboard_port, "px4-listen")

    def take(self, msg: Any, t: float) -> None:
        if msg.get_srcSystem() != self.sysid:
            return
        if msg.get_type() == "HEARTBEAT":
            mode = flavor_mode_name("px4", msg.custom_mode)
            self.beats.append(Beat(t, mode, bool(msg.base_mode & ARMED)))
        elif msg.get_type() == "STATUSTEXT":
            self.texts.append((t, str(msg.text)))

    def await_beat(self, ok: Callable[[Beat], bool], timeout_s: float) -> Beat:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            found = next((b for b in list(self.beats) if ok(b)), None)
            if found is not None:
                return found
            time.sleep(0.1)
        raise AssertionError(f"no such HEARTBEAT within {timeout_s:g} s: {self.modes()}")

    def modes(self) -> list[str]:
        """The modes PX4 reported, each change once."""
        out: list[str] = []
        for b in self.beats:
            if not out or out[-1] != b.mode:
                out.append(b.mode)
        return out


def truth_at(px4: Px4Sitl, t: float) -> Truth:
    """The last truth sample at or before ``t`` (monotonic)."""
    assert px4.truth is not None
    return next(s for s in reversed(px4.truth.samples) if s.t <= t)


def await_truth(
    px4: Px4Sitl, ok: Callable[[Truth, Truth], bool], timeout_s: float, window_s: float = 1.0
) -> Truth:
    """Until ``ok(window_s ago, now)`` holds on SIH's truth; the sample that made it hold."""
    assert px4.truth is not None
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        last = px4.truth.latest
        grown = last is not None and last.t - px4.truth.samples[0].t > window_s
        if last is not None and grown and ok(truth_at(px4, last.t - window_s), last):
            return last
        time.sleep(0.2)
    raise AssertionError(f"the truth never did it within {timeout_s:g} s: {px4.truth.latest}")


def drift_m(a: Truth, b: Truth) -> float:
    north, east = flat_earth_offset(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
    return math.hypot(north, east)


def trace(px4: Px4Sitl, listener: Px4Listener, at: Truth) -> str:
    """Every second from ``at``: how far from it, how high above home, PX4's mode."""
    assert px4.truth is not None
    out, t = [], at.t - 2.0
    while t <= px4.truth.samples[-1].t:
        s = truth_at(px4, t)
        mode = next((b.mode for b in reversed(listener.beats) if b.t <= t), "?")
        out.append(f"{t - at.t:+.0f}s {drift_m(at, s):.1f}m {s.alt_m - HOME_ALT_M:.1f}m {mode}")
        t += 1.0
    return "; ".join(out)


def hovering(a: Truth, b: Truth) -> bool:
    """Within 0.3 m sideways and up or down from ``a`` to ``b``."""
    return drift_m(a, b) < 0.3 and abs(b.alt_m - a.alt_m) < 0.3


@pytest.mark.parametrize(("action", "mode"), [("hold", "AUTO.LOITER"), ("land", "AUTO.LAND")])
def test_offboard_lost_in_flight_ends_in_px4s_configured_action(
    px4: Px4Sitl, tmp_path: Path, action: str, mode: str
) -> None:
    """The bridge killed on the first leg (no hand-over: the set-points stop). PX4 says
    "Failsafe activated" and goes from OFFBOARD to the action set: hold hovers, armed, where
    it could brake to; land comes down and disarms. PX4 was accelerating along the leg when
    the stream stopped and flew on for COM_OF_LOSS_T, so "where" is within 15 m of where it
    left OFFBOARD (measured: from 5-6 m/s it overshoots 12-17 m and comes back to 4-9 m from
    that point, hold, or lands 5-8 m from it)."""
    extra = () if action == "hold" else ("--set", "px4_offboard_loss_action=land")
    run = BridgeRun(tmp_path, px4.vehicle_url, *PYMAVLINK, *extra)
    listener = None
    try:
        await_state(run, "transit", 120)
        run.bridge.kill()  # no goodbye: the set-points stop, the port is free
        run.bridge.wait(timeout=10)
        cut = time.monotonic()
        listener = Px4Listener(px4)
        left = listener.await_beat(lambda b: b.mode != "OFFBOARD", 20.0)
        if action == "hold":  # three seconds hovering within 0.3 m, on SIH's truth
            end = await_truth(px4, hovering, 60.0, window_s=3.0)
        else:
            end = truth_at(px4, listener.await_beat(lambda b: not b.armed, 90.0).t)  # disarmed
        at_cut, at_left = truth_at(px4, cut), truth_at(px4, left.t)
        story = (listener.modes(), listener.texts, trace(px4, listener, at_cut))
    finally:
        if listener is not None:
            listener.close()
        run.stop()
    assert run.states()[-1] == "transit", run.states()  # the bridge was killed in OFFBOARD
    assert left.mode == mode, story  # straight from OFFBOARD to the action set
    assert "Failsafe activated" in " ".join(t for _, t in listener.texts), story
    assert "AUTO.RTL" not in listener.modes(), story  # not PX4's default (Position -> return)
    assert drift_m(at_left, end) < 15.0, story
    speed = drift_m(truth_at(px4, left.t - 1.0), at_left)
    if action == "hold":
        last = next(b for b in reversed(listener.beats) if b.t <= end.t)
        assert last.mode == mode and last.armed, story
        assert end.alt_m > HOME_ALT_M + 2.0, story  # hovering in the air, not landed
    else:
        assert abs(end.alt_m - HOME_ALT_M) < 0.5, story  # on the ground, then disarmed
    said = next(t for t, text in listener.texts if "Failsafe activated" in text)
    print(f"{action}: PX4 modes {listener.modes()}, {[t for _, t in listener.texts]} "
          f"{said - cut:.1f} s after the cut; "
          f"{mode} {left.t - cut:.1f} s after the cut at {speed:.1f} m/s, "
          f"{drift_m(at_left, end):.1f} m on to where it stopped "
          f"({end.t - cut:.1f} s after the cut); trace {story[2]}")  # fmt: skip


@pytest.mark.parametrize("backend", sorted(BACKENDS))
@pytest.mark.parametrize(
    ("action", "mode", "command"),
    [("hold", "AUTO.LOITER", dialect.MAV_CMD_DO_SET_MODE), ("land", "AUTO.LAND",
     dialect.MAV_CMD_NAV_LAND)],
)  # fmt: skip
def test_sigterm_in_flight_ends_in_the_bridges_safe_action_acknowledged_by_px4(
    px4: Px4Sitl, tmp_path: Path, action: str, mode: str, command: int, backend: str
) -> None:
    """SIGTERM on the first leg: the bridge commands its ``--fault-action``, logs PX4's
    mode (and, through pymavlink, records PX4's COMMAND_ACK to it: MAVSDK owns the vehicle link
    and its acknowledgements), and exits 0. Then, with the bridge gone, PX4's heartbeat shows
    the mode, with no failsafe of its own: hold hovers, armed, in the air near where the signal
    found it (braked from the leg's speed); land comes down there and disarms."""
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS[backend], "--fault-action", action)
    listener = None
    assert px4.truth is not None
    try:
        await_state(run, "transit", 120)
        signalled = time.monotonic()
        run.bridge.send_signal(signal.SIGTERM)
        code = run.bridge.wait(timeout=60)
        gone = time.monotonic()
        listener = Px4Listener(px4)  # on the port the bridge has left
        beat = listener.await_beat(lambda b: b.t > gone, 20.0)
        if action == "hold":  # three seconds hovering within 0.3 m, on SIH's truth
            end = await_truth(px4, hovering, 60.0, window_s=3.0)
        else:  # down and disarmed: the first disarmed heartbeat
            end = truth_at(px4, listener.await_beat(lambda b: not b.armed, 90.0).t)
            listener.await_beat(lambda b: b.t > end.t + 3.0, 20.0)  # what PX4 does after
        at_signal = truth_at(px4, signalled)
        story = (listener.modes(), listener.texts, trace(px4, listener, at_signal))
    finally:
        if listener is not None:
            listener.close()
        run.stop()
    err = run.err()
    assert code == 0, err[-3000:]
    assert f"deckhand bridge: {action}: the helicopter reports {mode}\n" in err, err[-3000:]
    safe = [a for a in run.events("mission.alarm") if a.startswith("safe state: ")]
    assert safe == [f"safe state: {action}: bridge stopped by a signal"], safe
    answered = acks(run.db, command)
    if backend == "pymavlink":
        assert answered, err[-3000:]
        last = answered[-1]
        assert (last["target_system"], last["target_component"]) == OURS, last
        assert last["result"] == dialect.MAV_RESULT_ACCEPTED, last
    assert beat.mode == mode, story  # after the bridge has gone
    # and nothing else until the end (PX4 left alone; disarmed after landing it shows the mode
    # that was asked before the hand-over, OFFBOARD, again: measured, not the bridge's doing)
    assert {b.mode for b in listener.beats if b.t <= end.t} == {mode}, story
    assert "Failsafe activated" not in " ".join(t for _, t in listener.texts), story
    # not flying away: braking from the leg's 5-6 m/s it overshoots up to ~15 m (measured),
    # then comes back towards where the signal found it
    farthest = max(drift_m(at_signal, t) for t in px4.truth.samples if signalled <= t.t <= end.t)
    assert farthest < 25.0, story
    assert drift_m(at_signal, end) < 15.0, story
    if action == "hold":
        hb = next(b for b in reversed(listener.beats) if b.t <= end.t)
        assert hb.mode == mode and hb.armed, story
        assert end.alt_m > HOME_ALT_M + 2.0, story  # hovering in the air, not landed
    else:
        assert abs(end.alt_m - HOME_ALT_M) < 0.5, story  # on the ground, then disarmed
    said = [ln for ln in err.splitlines() if ln.startswith("deckhand bridge: ")]
    ack = answered[-1]["result"] if answered else None
    print(f"{backend} {action}: exit 0 {gone - signalled:.1f} s after SIGTERM, {said[-1:]}, "
          f"ACK result {ack}; "
          f"PX4 modes {listener.modes()}, {farthest:.1f} m at most and "
          f"{drift_m(at_signal, end):.1f} m at the end from where the signal found it "
          f"({end.t - signalled:.1f} s after it); "
          f"trace {story[2]}")  # fmt: skip


#: vehicle_status.nav_state (PX4's NAVIGATION_STATE_*) by PX4's mode name.
NAV_STATES = {14: "OFFBOARD", 4: "AUTO.LOITER", 5: "AUTO.RTL", 18: "AUTO.LAND"}


def px4_topic(px4: Px4Sitl, topic: str) -> dict[str, str]:
    """One sample of a uORB topic from PX4's own shell (``listener TOPIC``), field by field."""
    out = px4.run("listener", topic, "-n", "1")
    return dict(re.findall(r"^\s+(\w+): (\S+)", out, flags=re.MULTILINE))


@dataclass(frozen=True, slots=True)
class Px4State:
    """What PX4's commander holds: mode, armed, which links it calls lost (monotonic ``t``)."""

    t: float
    mode: str
    armed: bool
    gcs_lost: bool
    offboard_lost: bool


def px4_state(px4: Px4Sitl) -> Px4State:
    status, flags = px4_topic(px4, "vehicle_status"), px4_topic(px4, "failsafe_flags")
    mode = NAV_STATES.get(int(status["nav_state"]), status["nav_state"])
    return Px4State(time.monotonic(), mode, status["arming_state"] == "2",
                    flags["gcs_connection_lost"] == "True",
                    flags["offboard_control_signal_lost"] == "True")  # fmt: skip


def await_px4(px4: Px4Sitl, ok: Callable[[Px4State], bool], seen: list[Px4State],
              timeout_s: float) -> Px4State:  # fmt: skip
    """PX4's state, polled from its shell into ``seen``, until ``ok``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        seen.append(px4_state(px4))
        if ok(seen[-1]):
            return seen[-1]
        time.sleep(0.3)
    raise AssertionError(f"PX4 never did it within {timeout_s:g} s: {seen[-5:]}")


def test_ground_station_lost_in_flight_ends_in_px4s_datalink_loss_action(
    px4: Px4Sitl, tmp_path: Path
) -> None:
    """The bridge frozen on the first leg (SIGSTOP: no HEARTBEAT, no set-point, its port still
    held, so PX4 is read from its own shell). COM_OF_LOSS_T 60 s (the offboard action hold),
    COM_DL_LOSS_T 5 s (land): PX4 calls the ground station lost with the offboard signal still
    counted alive, holds for COM_FAIL_ACT_T (5 s: "Failsafe activated: entering Hold for 5
    seconds") and lands, which the offboard failsafe would not have done (measured: AUTO.LOITER
    7.4 s after the freeze, AUTO.LAND 4.8 s later, disarmed 27 s after it, 17 m on)."""
    sets = ("px4_offboard_loss_s=60", "px4_datalink_loss_s=5", "px4_datalink_loss_action=land")
    run = BridgeRun(tmp_path, px4.vehicle_url, *PYMAVLINK, *(a for kv in sets
                    for a in ("--set", kv)))  # fmt: skip
    seen: list[Px4State] = []
    assert px4.truth is not None
    try:
        await_state(run, "transit", 120)
        run.bridge.send_signal(signal.SIGSTOP)
        frozen = time.monotonic()
        left = await_px4(px4, lambda s: s.mode != "OFFBOARD", seen, 40.0)
        landing = await_px4(px4, lambda s: s.mode == "AUTO.LAND", seen, 30.0)
        down = await_px4(px4, lambda s: not s.armed, seen, 90.0)
        log = px4.log()
    finally:
        run.bridge.kill()  # a stopped process takes SIGKILL
        run.stop()
    at_frozen, at_down = truth_at(px4, frozen), truth_at(px4, down.t)
    modes = [s.mode for s in seen]
    story = ([(round(s.t - frozen, 1), s.mode, s.gcs_lost, s.offboard_lost) for s in seen
              if s is seen[0] or s.mode != seen[seen.index(s) - 1].mode], log[-2500:])  # fmt: skip
    assert run.states()[-1] == "transit", run.states()  # frozen in OFFBOARD
    assert left.gcs_lost and not left.offboard_lost, story  # the data link, not the set-points
    assert "Connection to ground station lost" in log, story  # PX4's own words
    # NAV_DLL_ACT's action waits COM_FAIL_ACT_T (5 s) in Hold first; the offboard one did not
    assert "Failsafe activated: entering Hold for 5 seconds" in log, story
    assert down.mode == "OFFBOARD", story  # disarmed, PX4 shows the mode asked before again
    assert "AUTO.RTL" not in modes, story
    assert set(modes[: modes.index("AUTO.LAND")]) <= {"OFFBOARD", "AUTO.LOITER"}, story
    assert abs(at_down.alt_m - HOME_ALT_M) < 0.5, story  # landed, then disarmed
    assert drift_m(at_frozen, at_down) < 40.0, story  # down near where it was frozen
    print(
        f"datalink: PX4 left OFFBOARD for {left.mode} {left.t - frozen:.1f} s after the "
        f"freeze, AUTO.LAND {landing.t - frozen:.1f} s, disarmed {down.t - frozen:.1f} s, "
        f"{drift_m(at_frozen, at_down):.1f} m from where it was frozen; {story[0]}"
    )
