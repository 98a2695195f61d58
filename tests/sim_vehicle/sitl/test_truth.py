"""The truth's clock ties and its DO_GRIPPER instants, without a SITL: real replayed platform
frames, real pymavlink bytes, and the simulated helicopter's own SIMSTATE stream."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sim_vehicle.heli.mavlink_streams import Streams
from sim_vehicle.sitl.truth import Case, LowerEnvelope, PlatformTruth, TruthError, gripper_commands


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
