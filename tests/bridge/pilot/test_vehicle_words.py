"""The autopilot's own words as records: PX4's STATUSTEXT (as measured on PX4 SITL) and refusals."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission.commands import Record
from bridge.mission.events import CommandAck, VehicleText
from bridge.pilot.vehicle_words import VehicleWords, result_named

CRITICAL, INFO = mavlink.MAV_SEVERITY_CRITICAL, mavlink.MAV_SEVERITY_INFO
#: PX4 SITL's refusal of an early arm, in its two STATUSTEXT chunks (50 characters, then 1)
DENIED = ("Arming denied: Resolve system health failures firs", "t")


def test_px4s_chunked_refusal_is_one_alarm_in_its_own_words() -> None:
    words = VehicleWords()
    assert words.records([VehicleText(DENIED[0], CRITICAL)], 1.0) == []
    out = words.records([VehicleText(DENIED[1], CRITICAL)], 1.05)
    assert out == [
        Record(1.05, "alarm", "vehicle", "Arming denied: Resolve system health failures first")
    ]


def test_a_full_text_without_continuation_is_said_when_the_next_arrives() -> None:
    words = VehicleWords()
    words.records([VehicleText(DENIED[0], CRITICAL)], 1.0)
    out = words.records([VehicleText("Armed by external command", INFO)], 3.0)
    assert [(r.kind, r.detail) for r in out] == [
        ("alarm", DENIED[0]), ("info", "Armed by external command"),
    ]  # fmt: skip


def test_a_repeated_text_is_recorded_once_within_the_repeat_time() -> None:
    words = VehicleWords()
    text = VehicleText("Preflight Fail: heading estimate not stable", CRITICAL)
    assert len(words.records([text], 0.0)) == 1
    assert words.records([text], 5.0) == []
    assert len(words.records([text], 10.5)) == 1


def test_a_refused_command_names_the_mavlink_result() -> None:
    out = VehicleWords().records([CommandAck("mode", False, "MAV_RESULT 1")], 2.0)
    assert out == [
        Record(2.0, "alarm", "vehicle refused", "mode: MAV_RESULT 1 (TEMPORARILY_REJECTED)")
    ]
    assert result_named("COMMAND_DENIED: arming refused") == "COMMAND_DENIED: arming refused"
    assert VehicleWords().records([CommandAck("arm", True)], 2.0) == []


def test_a_text_put_together_already_is_not_held() -> None:
    """MAVSDK hands over PX4's chunks joined, with PX4's closing tab: longer than 50."""
    words = VehicleWords()
    joined = "".join(DENIED) + "\t"
    assert [r.detail for r in words.records([VehicleText(joined, CRITICAL)], 1.0)] == [
        "".join(DENIED)
    ]
    out = words.records([VehicleText("Arm auth: No response", CRITICAL)], 1.1)
    assert [r.detail for r in out] == ["Arm auth: No response"]
