"""The truth's clock ties and its DO_GRIPPER instants, without a SITL: real replayed platform
frames, real pymavlink bytes, and the simulated helicopter's own SIMSTATE stream."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import flat_earth_point
from sim_vehicle.heli.mavlink_streams import Streams
from sim_vehicle.sitl.launch import platform_home
from sim_vehicle.sitl.truth import (
    HANDLE_M,
    Case,
    LowerEnvelope,
    PlatformTruth,
    TruthError,
    gripper_commands,
    judge_truth,
)


def test_the_platform_offset_is_found_from_recorded_frames_late_by_varying_delays() -> None:
    truth = PlatformTruth(Case(), until_s=20.0)
    # As the bridge records them: from frame 40 on (the first ones lost), each 3.25 s of
    # clock offset plus 0-30 ms of delivery, one frame missing on the way.
    recorded = [
        (t + 3.25 + 0.01 * (k % 4), vn, ve, h)
        for k, (t, vn, ve, h) in enumerate(truth.frames[40:300])
        if k != 17
    ]
    assert truth.offset_to(recorded) == pytest.approx(3.25, abs=1e-9)


def test_a_frame_that_is_not_the_replays_is_refused() -> None:
    truth = PlatformTruth(Case(), until_s=20.0)
    recorded = [(t, vn, ve, h) for t, vn, ve, h in truth.frames[40:100]]
    t, vn, ve, h = recorded[30]
    recorded[30] = (t, vn + 0.5, ve, h)  # a platform of another seed, or a spoofed frame
    with pytest.raises(TruthError, match="not the replay's"):
        truth.offset_to(recorded)


def test_the_lower_envelope_follows_a_clock_that_drifts() -> None:
    # A vehicle clock 0.2% fast (the SITL kept 5.01x at 5x), every message 5-40 ms late.
    pairs = [(b, 100.0 + b * 0.998 + 0.005 + 0.035 * ((b * 7) % 1)) for b in range(0, 400)]
    env = LowerEnvelope(pairs, window_s=20.0)
    for b in (30.0, 200.0, 370.0):
        assert env.offset(b) == pytest.approx(100.0 - 0.002 * b + 0.005, abs=0.01)


def test_each_do_gripper_is_taken_once_at_the_moment_it_was_sent() -> None:
    mav = mavlink.MAVLink(None, 255, 190)

    def gripper(action: int) -> bytes:
        cmd = mavlink.MAV_CMD_DO_GRIPPER
        return bytes(mav.command_long_encode(1, 1, cmd, 0, 1, action, 0, 0, 0, 0, 0).pack(mav))

    hb = bytes(mav.heartbeat_encode(6, 8, 0, 0, 0).pack(mav))
    grab, release = mavlink.GRIPPER_ACTION_GRAB, mavlink.GRIPPER_ACTION_RELEASE
    raw = [(10.0, hb + gripper(grab)), (12.0, gripper(grab)),  # a retry 2 s on
           (40.0, gripper(release)), (70.0, gripper(grab)), (71.0, hb)]  # fmt: skip
    assert gripper_commands(raw) == [(10.0, True), (40.0, False), (70.0, True)]


def test_the_simulated_helicopter_sends_simstate_just_after_attitude() -> None:
    streams = Streams("ardupilot")
    streams.set_interval(mavlink.MAVLINK_MSG_ID_SIMSTATE, 20_000)  # asked before ATTITUDE
    streams.request_data_stream(mavlink.MAV_DATA_STREAM_EXTRA1, 50, True)
    due = streams.due(0.0)
    i = due.index(mavlink.MAVLINK_MSG_ID_ATTITUDE)
    assert due[i + 1] == mavlink.MAVLINK_MSG_ID_SIMSTATE


def _recording(path: Path, truth: PlatformTruth, offset_s: float, grab_at_s: float) -> None:
    """A bridge recording as ``judge_truth`` reads it: the replayed frames arriving
    ``offset_s`` after their delivery, the mission in GRAB over point 1 from ``grab_at_s``,
    one DO_GRIPPER grab sent then, a vehicle position at each of a few instants."""
    mav = mavlink.MAVLink(None, 255, 190)
    cmd = mav.command_long_encode(2, 1, mavlink.MAV_CMD_DO_GRIPPER, 0, 1,
                                  mavlink.GRIPPER_ACTION_GRAB, 0, 0, 0, 0, 0)  # fmt: skip
    with sqlite3.connect(path) as c:
        c.execute("create table targets (id integer primary key, t_s, v_north_m_s, v_east_m_s,"
                  " heading_deg)")  # fmt: skip
        c.execute("create table vehicle_positions (id integer primary key, t_s, time_boot_ms,"
                  " lat_deg, lon_deg)")  # fmt: skip
        c.execute("create table events (id integer primary key, t_s, kind, detail)")
        c.execute("create table raw_chunks (id integer primary key, t_s, data, link, outgoing)")
        frames = [(t + offset_s, vn, ve, h) for t, vn, ve, h in truth.frames[:400]]
        c.executemany("insert into targets (t_s, v_north_m_s, v_east_m_s, heading_deg) "
                      "values (?, ?, ?, ?)", frames)  # fmt: skip
        c.executemany("insert into vehicle_positions (t_s, time_boot_ms, lat_deg, lon_deg) "
                      "values (?, 0, 0, 0)", [(offset_s + k,) for k in range(30)])  # fmt: skip
        legs = [(grab_at_s - 5, "align"), (grab_at_s, "grab"), (grab_at_s + 3, "align")]
        c.executemany("insert into events (t_s, kind, detail) values (?, 'mission.state', ?)",
                      [(offset_s + t, json.dumps({"name": n, "detail": "bucket 1 point 1"}))
                       for t, n in legs])  # fmt: skip
        c.execute("insert into raw_chunks (t_s, data, link, outgoing) values (?, ?, 'vehicle', 1)",
                  (offset_s + grab_at_s, bytes(cmd.pack(mav))))  # fmt: skip


def test_px4s_truth_stamped_on_arrival_judges_the_grab_on_the_bridges_clock(
    tmp_path: Path,
) -> None:
    """PX4's SIH truth has no clock: stamped on the bridge's clock (platform time + the
    recording's offset), a body that holds the hook
    exactly over point 1 at the handle's height judges the grab on the point, and one 0.3 m
    beside it off the point."""
    case, home, hook_m, offset_s, grab_s = Case(), platform_home(), 1.0, 1_000.0, 12.0
    truth = PlatformTruth(case, until_s=30.0)
    handle_up = truth.deck_alt_m - home[2] + HANDLE_M
    db = tmp_path / "bridge.sqlite"
    _recording(db, truth, offset_s, grab_s)
    for beside_m, ok in ((0.0, True), (0.3, False)):
        samples = []
        for k in range(25 * 20):  # 25 Hz, 20 s
            t = 2.0 + k / 25
            n, e, *_ = truth.point(t, 1, home)
            lat, lon = flat_earth_point(home[0], home[1], n + beside_m, e)
            samples.append((offset_s + t, lat, lon, home[2] + handle_up + hook_m))
        flown = judge_truth(db, samples, case, home, hook_m)
        (check,) = flown.checks
        assert (check.action, check.bucket, check.point) == ("grab", 1, 1)
        assert check.distance_m == pytest.approx(beside_m, abs=0.01)
        assert check.height_m == pytest.approx(0.0, abs=0.01)
        assert check.ok is ok
        assert flown.low_errors_m and max(flown.low_errors_m) == pytest.approx(beside_m, abs=0.01)
