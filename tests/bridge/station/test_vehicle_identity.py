"""One vehicle on the vehicle link: the pin, foreign systems, bad values, ACKs for others.

Real pymavlink senders on loopback UDP into a running Station (and the Pilot on it); the pure
parts (``VehicleState.origin``, ``invalid_reason``, ``events_from_mavlink``) directly.
"""

from __future__ import annotations

import asyncio
import math
import socket
from collections.abc import Iterator

import pytest
from link_helpers import wait_for
from mav_helpers import MAV, Sender

from bridge.mission import Record
from bridge.mission.events import CommandAck
from bridge.mission.vehicle_events import events_from_mavlink
from bridge.pilot.pilot import Pilot
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import LinkEvent, LinkSpec, Station, VehicleMessage
from bridge.station.vehicle_checks import invalid_reason
from bridge.station.vehicle_state import VehicleState

M = MAV


def one(data: bytes) -> object:
    (msg,) = MavlinkParser().feed(data)
    return msg


def gcs_heartbeat(sender: Sender) -> bytes:
    return sender.pack(sender.mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID,
                                                   0, 0, M.MAV_STATE_ACTIVE))  # fmt: skip


def attitude(sender: Sender, roll: float = 0.1) -> bytes:
    return sender.pack(sender.mav.attitude_encode(1000, roll, 0.0, 1.0, 0.0, 0.0, 0.0))


def ack(sender: Sender, to: tuple[int, int], result: int = M.MAV_RESULT_DENIED) -> bytes:
    msg = sender.mav.command_ack_encode(M.MAV_CMD_COMPONENT_ARM_DISARM, result, 0, 0, *to)
    return sender.pack(msg)


# --- the pin (pure) --------------------------------------------------------------------------


def test_first_autopilot_heartbeat_pins_system_and_component() -> None:
    state = VehicleState()
    qgc, heli, gimbal = Sender(255, 190), Sender(1, 1), Sender(1, 154)
    assert state.origin(one(gcs_heartbeat(qgc))) == "unpinned"  # a ground station never pins
    assert state.origin(one(heli.position(32.0, 118.0, 5.0))) == "unpinned"
    assert state.pinned is None
    assert state.origin(one(heli.heartbeat())) == "vehicle" and state.pinned == (1, 1)
    assert state.origin(one(gimbal.heartbeat(mav_type=M.MAV_TYPE_GIMBAL))) == "unpinned"
    assert state.origin(one(Sender(2, 1).heartbeat())) == "foreign"
    assert state.origin(one(gcs_heartbeat(qgc))) == "foreign"
    assert not state.update(one(Sender(2, 1).position(10.0, 10.0, 99.0)), 1.0)
    assert state.update(one(heli.position(32.0, 118.0, 5.0)), 1.0)
    assert state.position is not None and state.position.lat_deg == pytest.approx(32.0)


def test_given_system_is_pinned_before_it_is_heard() -> None:
    state = VehicleState(system_id=7)
    assert state.origin(one(Sender(2, 1).heartbeat())) == "foreign"  # first, but not ours
    assert state.pinned is None and state.heartbeat is None
    assert state.origin(one(Sender(7, 1).heartbeat())) == "vehicle"
    assert state.pinned == (7, 1)


# --- values (pure) ---------------------------------------------------------------------------


def test_invalid_values_named() -> None:
    heli = Sender(1, 1)
    assert invalid_reason(one(attitude(heli))) is None
    assert invalid_reason(one(heli.position(32.0, 118.0, 5.0))) is None
    assert "roll nan is not finite" in (invalid_reason(one(attitude(heli, math.nan))) or "")
    assert "roll inf" in (invalid_reason(one(attitude(heli, math.inf))) or "")
    far = one(heli.position(95.0, 118.0, 5.0))
    assert invalid_reason(far) == "GLOBAL_POSITION_INT from 1: latitude 95 out of range"
    assert "longitude" in (invalid_reason(one(heli.position(32.0, 181.0, 5.0))) or "")
    gps = heli.mav.gps_raw_int_encode(0, 3, 0, 1_900_000_000, 0, 0, 0, 0, 0, 9)
    assert "longitude 190" in (invalid_reason(one(heli.pack(gps))) or "")
    ned = heli.mav.local_position_ned_encode(0, 1.0, math.nan, 0.0, 0.0, 0.0, 0.0)
    assert "y nan" in (invalid_reason(one(heli.pack(ned))) or "")
    # ArduPilot (its heli SITL) sends HOME_POSITION with q all NaN ("unknown"): taken.
    home = heli.mav.home_position_encode(320_000_000, 1_180_000_000, 0, 0.0, 0.0, 0.0,
                                         [math.nan] * 4, 0.0, 0.0, 0.0)  # fmt: skip
    assert invalid_reason(one(heli.pack(home))) is None
    far_home = heli.mav.home_position_encode(950_000_000, 1_180_000_000, 0, 0.0, 0.0, 0.0,
                                             [math.nan] * 4, 0.0, 0.0, 0.0)  # fmt: skip
    assert "latitude 95" in (invalid_reason(one(heli.pack(far_home))) or "")


def test_acks_for_another_ground_station_give_no_event() -> None:
    heli = Sender(1, 1)
    ours = (255, 190)
    assert events_from_mavlink(one(ack(heli, (254, 190))), "ardupilot", ours) == []
    assert events_from_mavlink(one(ack(heli, (255, 1))), "ardupilot", ours) == []
    for to in ((255, 190), (0, 0), (255, 0)):
        events = events_from_mavlink(one(ack(heli, to)), "ardupilot", ours)
        assert events == [CommandAck("arm", False, f"MAV_RESULT {M.MAV_RESULT_DENIED}")]


# --- a running station and pilot -----------------------------------------------------------


@pytest.fixture
def tx() -> Iterator[socket.socket]:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    yield s
    s.close()


async def test_station_takes_only_the_pinned_vehicle(tx: socket.socket) -> None:
    async with Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")]) as station:
        sub = station.subscribe("t", kinds=[VehicleMessage, LinkEvent])
        addr = station.links["heli"].local_address
        assert addr is not None
        heli, fake, qgc = Sender(1, 1), Sender(2, 1), Sender(255, 190)
        wire = [
            gcs_heartbeat(qgc),  # before the pin: untrusted, not (yet) foreign
            heli.heartbeat(custom_mode=5),
            heli.position(32.0, 118.0, 5.0),
            fake.heartbeat(custom_mode=4, armed=True),
            fake.position(10.0, 10.0, 99.0),
            fake.heartbeat(custom_mode=4, armed=True),
            gcs_heartbeat(qgc),
            heli.position(32.0001, 118.0, 6.0),
        ]
        for data in wire:  # one datagram each, in order
            tx.sendto(data, addr)
        events: list[object] = []
        while sum(isinstance(e, VehicleMessage) for e in events) < len(wire):
            events.append(await asyncio.wait_for(sub.get(), 10))
        trusted = [
            (e.system, e.type) for e in events if isinstance(e, VehicleMessage) and e.trusted
        ]
        assert trusted == [(1, "HEARTBEAT"), (1, "GLOBAL_POSITION_INT"), (1, "GLOBAL_POSITION_INT")]
        foreign = [e.detail for e in events if isinstance(e, LinkEvent) and e.kind == "foreign"]
        assert foreign == ["another system 2 on the vehicle link",
                           "another system 255 on the vehicle link"]  # fmt: skip
        snap = station.vehicle().snapshot(station.now())
        assert snap.mode == "LOITER" and not snap.armed
        assert snap.position is not None and snap.position.alt_rel_m == pytest.approx(6.0)
        assert station.link_stats("heli").foreign == 4


async def test_bad_values_change_nothing_and_are_counted(tx: socket.socket) -> None:
    async with Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")]) as station:
        sub = station.subscribe("t", kinds=[VehicleMessage, LinkEvent])
        addr = station.links["heli"].local_address
        assert addr is not None
        heli = Sender(1, 1)
        wire = [heli.heartbeat(), attitude(heli, 0.2), heli.position(32.0, 118.0, 5.0),
                attitude(heli, math.nan), heli.position(95.0, 118.0, 50.0)]  # fmt: skip
        for data in wire:
            tx.sendto(data, addr)
        events: list[object] = []
        while sum(isinstance(e, VehicleMessage) for e in events) < len(wire):
            events.append(await asyncio.wait_for(sub.get(), 10))
        refused = [e.type for e in events if isinstance(e, VehicleMessage) and not e.trusted]
        assert refused == ["ATTITUDE", "GLOBAL_POSITION_INT"]
        invalid = [e.detail for e in events if isinstance(e, LinkEvent) and e.kind == "invalid"]
        # Both are counted; the second, within a second of the first, is not told again.
        assert invalid == ["ATTITUDE from 1: roll nan is not finite"]
        snap = station.vehicle().snapshot(station.now())
        assert snap.attitude is not None and snap.attitude.roll_deg == pytest.approx(
            math.degrees(0.2)
        )
        assert snap.position is not None and snap.position.lat_deg == pytest.approx(32.0)
        stats = station.link_stats("heli")
        assert stats.invalid_values == 2 and "invalid 2" in stats.line()


async def test_pilot_ignores_others_acks_foreigners_and_bad_values(tx: socket.socket) -> None:
    links = [LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
             LinkSpec("vehicle", "udp:127.0.0.1:0", "vehicle")]  # fmt: skip
    async with Station(links) as station:
        pilot = Pilot(station)
        records: list[Record] = []
        pilot.add_listener(records.append)
        task = asyncio.get_running_loop().create_task(pilot.run())
        addr = station.links["vehicle"].local_address
        assert addr is not None
        heli, fake = Sender(1, 1), Sender(2, 1)
        world = pilot.mission.world
        try:
            tx.sendto(heli.heartbeat() + heli.position(32.0, 118.0, 5.0), addr)
            await wait_for(lambda: world.position is not None)
            tx.sendto(ack(heli, (254, 190)), addr)  # the vehicle answering another GCS
            tx.sendto(ack(fake, (255, 190)), addr)  # someone else answering us
            tx.sendto(fake.heartbeat(armed=True) + fake.position(10.0, 10.0, 99.0), addr)
            tx.sendto(heli.position(95.0, 118.0, 50.0), addr)  # out of range
            tx.sendto(ack(heli, (255, 190)), addr)  # the vehicle answering us: taken
            await wait_for(lambda: any(r.name == "arm refused" for r in records))
            await wait_for(lambda: any(r.name == "invalid values" for r in records))
        finally:
            await pilot.stop()
            await asyncio.gather(task, return_exceptions=True)
        assert [r.name for r in records].count("arm refused") == 1
        assert world.position is not None and world.position.lat_deg == pytest.approx(32.0)
        assert not world.armed
        alarms = [(r.name, r.detail) for r in records if r.kind == "alarm"]
        assert ("foreign traffic", "vehicle: another system 2 on the vehicle link") in alarms
        assert pilot.vehicle.encoder.target_system == 1
