"""Answers for another ground station: COMMAND_ACK, mission items carry their
addressee, and only those for us (or for everyone, 0) may move the bridge.

Two real pymavlink ground stations share the vehicle's link: ours (255, 190, the bridge's
default) and MAVProxy's (255, 230). The vehicle (1, 1) answers each.
"""

from __future__ import annotations

from mav_helpers import MAV, Sender

from bridge.station.addressing import for_us
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.vehicle_state import interpret

OURS = (255, 190)
MAVPROXY = (255, 230)


def _vehicle_answers() -> list[object]:
    v = Sender(1, 1).mav
    msgs = [
        v.command_ack_encode(MAV.MAV_CMD_NAV_LAND, MAV.MAV_RESULT_ACCEPTED, 0, 0, *MAVPROXY),
        v.command_ack_encode(MAV.MAV_CMD_NAV_LAND, MAV.MAV_RESULT_DENIED, 0, 0, *OURS),
        v.command_ack_encode(MAV.MAV_CMD_DO_SET_MODE, MAV.MAV_RESULT_ACCEPTED, 0, 0, 0, 0),
        v.mission_request_int_encode(*MAVPROXY, 0, 0),
        v.mission_ack_encode(*OURS, MAV.MAV_MISSION_ACCEPTED, 0),
        v.param_value_encode(b"H_RSC_RUNUP_TIME", 10.0, MAV.MAV_PARAM_TYPE_REAL32, 900, 12),
        v.mission_count_encode(*MAVPROXY, 4),
    ]
    data = b"".join(bytes(m.pack(v)) for m in msgs)
    return MavlinkParser().feed(data)


def test_only_answers_for_us_or_everyone_are_ours() -> None:
    got = _vehicle_answers()
    assert [m.get_type() for m in got if for_us(m, OURS)] == [  # type: ignore[attr-defined]
        "COMMAND_ACK", "COMMAND_ACK", "MISSION_ACK", "PARAM_VALUE",
    ]  # fmt: skip
    ours = [interpret(m, 0.0) for m in got if for_us(m, OURS)][:2]
    assert [a.result for a in ours] == [MAV.MAV_RESULT_DENIED, MAV.MAV_RESULT_ACCEPTED]  # type: ignore[union-attr]
    assert len([m for m in got if for_us(m, MAVPROXY)]) == 5


def test_the_signing_watch_counts_only_answers_for_us() -> None:
    """An answer to another ground station's command must not hide that ours go unanswered."""
    parser = MavlinkParser()
    v = Sender(1, 1)
    ack = v.mav.command_ack_encode(MAV.MAV_CMD_NAV_LAND, MAV.MAV_RESULT_ACCEPTED, 0, 0, *MAVPROXY)
    parser.feed(v.pack(ack))
    assert parser.signing_counts(OURS).acks == 0 and parser.signing_counts().acks == 1
    bcast = v.mav.command_ack_encode(MAV.MAV_CMD_DO_SET_MODE, MAV.MAV_RESULT_ACCEPTED, 0, 0, 0, 0)
    parser.feed(v.pack(bcast))
    assert parser.signing_counts(OURS).acks == 1 and parser.signing_counts(MAVPROXY).acks == 2
