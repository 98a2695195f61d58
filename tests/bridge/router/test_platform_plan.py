"""The platform's bucket points and areas for other ground stations, with pymavlink clients.

The platform sends real STATUS and TARGETS frames on its UDP link; ground stations on
endpoints read the named values and download the fence and the rally set from the platform's
system (17) by the mission protocol, as a ground station does from a vehicle.
"""

from __future__ import annotations

import asyncio
import itertools
import math
import socket
from collections.abc import AsyncIterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from router_peers import Peer, counted, kind, types_from

from bridge.router.beacon import PlatformBeacon
from bridge.router.endpoint import parse_endpoint
from bridge.router.platform_plan import AREA_LENGTH_M, AREA_WIDTH_M, area_corners
from bridge.router.router import Router
from bridge.station.link_spec import LinkSpec
from bridge.station.station import Station
from protocol import Status, Targets
from protocol.codec import encode
from protocol.geodesy import body_to_ned, flat_earth_offset, flat_earth_point

M = mavlink
ANTENNA = (52.0, 4.0)
ALT_M = 12.5
HEADING_DEG = 30.0
FENCE, RALLY = M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY


def bucket_points(heading_deg: float = HEADING_DEG) -> tuple[tuple[float, float], ...]:
    """The simulator's layout: a 2 x 2 grid 6 m left (1-4) and right (5-8) of the antenna."""
    out = []
    for right0 in (-6.0, 6.0):
        for forward, right in ((0.6, -0.3), (0.6, 0.3), (-0.6, -0.3), (-0.6, 0.3)):
            north, east = body_to_ned(forward, right0 + right, heading_deg)
            out.append(flat_earth_point(*ANTENNA, north, east))
    return tuple(out)


TARGETS = Targets(bucket_points(), 0.0, 0.0, HEADING_DEG)
STATUS = Status(*ANTENNA, ALT_M, *ANTENNA, 0, 3, 12, 0.8, 0x01, 0)


@pytest.fixture
async def rig() -> AsyncIterator[tuple[Router, PlatformBeacon, dict[str, Peer]]]:
    peers = {"gcs": Peer(255, 190), "mp": Peer(254, 1), "ro": Peer(252, 1)}
    urls = {n: f"udpout:127.0.0.1:{p.port}" for n, p in peers.items()}
    urls["ro"] += "?readonly=1"
    specs = [parse_endpoint(u, n) for n, u in urls.items()]
    links = [LinkSpec("vehicle", "udp:127.0.0.1:0", "vehicle")]
    links += [LinkSpec("platform", "udp:127.0.0.1:0", "platform")]
    links += [LinkSpec(s.name, s.url, "endpoint") for s in specs]
    station = Station(links, silence_s=None)
    router = Router(station, "vehicle", specs)
    beacon = PlatformBeacon(station, "platform", router)
    await station.start()
    router.start()
    beat = asyncio.get_running_loop().create_task(beacon.run())
    heli_address = station.links["vehicle"].local_address
    platform_address = station.links["platform"].local_address
    assert heli_address is not None and platform_address is not None
    peers["heli"] = Peer(1, 1, ("127.0.0.1", heli_address[1]))
    peers["heli"].heartbeat(M.MAV_TYPE_HELICOPTER)
    for name in ("gcs", "mp", "ro"):
        await peers[name].until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
        peers[name].heartbeat()
        await counted(router, name, "from", 1)
    platform = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for seq, msg in enumerate((STATUS, TARGETS)):
        platform.sendto(encode(msg, seq), ("127.0.0.1", platform_address[1]))
    await peers["gcs"].until(kind("GLOBAL_POSITION_INT"))  # the beacon has the platform
    yield router, beacon, peers
    beat.cancel()
    await router.stop()
    await station.stop()
    platform.close()
    for p in peers.values():
        p.sock.close()


def _item(m: Any) -> bool:
    return m.get_type() in ("MISSION_ITEM_INT", "MISSION_ACK")


async def download(peer: Peer, mission_type: int, legacy: bool = False) -> list[Any]:
    """The mission protocol's download from system 17, as a ground station does it."""
    peer.send(peer.mav.mission_request_list_encode(17, 1, mission_type))
    (*_, count) = await peer.until(kind("MISSION_COUNT", mission_type=mission_type))
    assert (count.target_system, count.target_component) == (255, 190)
    assert count.get_srcSystem() == 17
    items = []
    for seq in range(count.count):
        request = peer.mav.mission_request_encode if legacy else peer.mav.mission_request_int_encode
        peer.send(request(17, 1, seq, mission_type))
        (*_, item) = await peer.until(_item)
        assert item.get_type() == "MISSION_ITEM_INT" and item.seq == seq
        assert item.mission_type == mission_type and item.target_system == 255
        items.append(item)
    peer.send(peer.mav.mission_ack_encode(17, 1, M.MAV_MISSION_ACCEPTED, mission_type))
    return items


def _inside(point: tuple[float, float], corners: list[tuple[float, float]]) -> bool:
    """Whether ``point`` is inside the convex polygon ``corners`` (either winding)."""
    ne = [flat_earth_offset(*point, *c) for c in corners]
    cross = [a[0] * b[1] - a[1] * b[0] for a, b in zip(ne, ne[1:] + ne[:1], strict=True)]
    return all(c > 0 for c in cross) or all(c < 0 for c in cross)


async def test_the_fence_is_the_two_areas_round_their_points(rig: Any) -> None:
    _, _, peers = rig
    items = await download(peers["gcs"], FENCE)
    assert len(items) == 8
    assert {i.command for i in items} == {M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION}
    assert [(i.param1, i.param2) for i in items] == [(4, 0)] * 4 + [(4, 1)] * 4
    assert {i.frame for i in items} == {M.MAV_FRAME_GLOBAL_INT}
    for area in range(2):
        corners = [(i.x / 1e7, i.y / 1e7) for i in items[4 * area : 4 * area + 4]]
        assert all(_inside(p, corners) for p in TARGETS.points[4 * area : 4 * area + 4])
        assert not any(_inside(p, corners) for p in TARGETS.points[4 - 4 * area : 8 - 4 * area])
        sides = [math.hypot(*flat_earth_offset(*a, *b)) for a, b in itertools.pairwise(corners)]
        assert sides == pytest.approx([AREA_WIDTH_M, AREA_LENGTH_M, AREA_WIDTH_M], abs=0.01)


async def test_the_rally_set_is_the_eight_bucket_points(rig: Any) -> None:
    _, beacon, peers = rig
    for legacy in (False, True):  # MISSION_REQUEST_INT, and the deprecated MISSION_REQUEST
        items = await download(peers["gcs"], RALLY, legacy=legacy)
        assert {i.command for i in items} == {M.MAV_CMD_NAV_RALLY_POINT}
        got = [(i.x / 1e7, i.y / 1e7) for i in items]
        assert got == [pytest.approx(p, abs=1.5e-7) for p in TARGETS.points]  # the wire's 1e-7
        assert {i.z for i in items} == {ALT_M}
    assert beacon.plans.served == 16
    assert await download(peers["gcs"], M.MAV_MISSION_TYPE_MISSION) == []  # no flight plan


async def test_answers_go_to_the_asker_only_and_nothing_to_the_vehicle(rig: Any) -> None:
    router, _, peers = rig
    gcs, mp, ro, heli = peers["gcs"], peers["mp"], peers["ro"], peers["heli"]
    await download(gcs, FENCE)
    ro.send(ro.mav.mission_request_list_encode(17, 1, FENCE))  # read-only: refused
    await counted(router, "ro", "readonly", 1)
    gcs.send(gcs.mav.mission_count_encode(17, 1, 3, FENCE))  # an upload: denied
    (*_, ack) = await gcs.until(kind("MISSION_ACK"))
    assert (ack.type, ack.mission_type) == (M.MAV_MISSION_DENIED, FENCE)
    gcs.send(gcs.mav.mission_request_int_encode(17, 1, 8, FENCE))  # past the end
    (*_, ack) = await gcs.until(kind("MISSION_ACK"))
    assert ack.type == M.MAV_MISSION_INVALID_SEQUENCE
    gcs.heartbeat()  # the marker: it reaches the vehicle after everything above
    got = await heli.until(kind("HEARTBEAT", type=M.MAV_TYPE_GCS))
    assert not [t for t in types_from(got, 255) if t.startswith("MISSION")]
    assert types_from(got, 252) == []  # nothing of the read-only one's
    heli.heartbeat(M.MAV_TYPE_HELICOPTER)  # the marker for the other ground stations
    for peer in (mp, ro):
        got = await peer.until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
        assert not [t for t in types_from(got, 17) if t.startswith("MISSION")]
    assert router.counts["gcs", "to_served"] == 1 + 8 + 1 + 2  # list, items, ack; the two above


async def test_named_values_place_each_point_from_the_beacons_position(rig: Any) -> None:
    router, beacon, peers = rig
    gcs = peers["gcs"]
    got = await gcs.until(lambda m: m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "DROP_E")
    named = {m.name: m.value for m in got if m.get_type() == "NAMED_VALUE_FLOAT"}
    assert len(named) == 20
    (position,) = [m for m in gcs.got if m.get_type() == "GLOBAL_POSITION_INT"]
    antenna = (position.lat / 1e7, position.lon / 1e7)
    for i, point in enumerate(TARGETS.points, 1):
        north, east = flat_earth_offset(*antenna, *point)
        assert (named[f"PT{i}_N"], named[f"PT{i}_E"]) == pytest.approx((north, east), abs=0.01)
    assert math.hypot(named["PICK_N"], named["PICK_E"]) == pytest.approx(6.0, abs=0.01)
    assert math.hypot(named["DROP_N"], named["DROP_E"]) == pytest.approx(6.0, abs=0.01)
    # once a second of the platform's frames: four TARGETS over 1.2 s give two batches
    t0 = router.station.now() + 10.0
    for dt in (0.0, 0.5, 1.0, 1.2):
        beacon.take(TARGETS, t0 + dt)
    gcs.send(gcs.mav.mission_request_list_encode(17, 1, M.MAV_MISSION_TYPE_MISSION))  # marker
    got = await gcs.until(kind("MISSION_COUNT"))
    assert types_from(got, 17).count("GLOBAL_POSITION_INT") == 4
    assert types_from(got, 17).count("NAMED_VALUE_FLOAT") == 40


def test_an_area_is_its_points_centre_turned_with_the_heading() -> None:
    points = bucket_points(heading_deg=90.0)[:4]
    corners = area_corners(points, 90.0)
    centre = (sum(p[0] for p in points) / 4, sum(p[1] for p in points) / 4)
    front_left = flat_earth_offset(*centre, *corners[0])
    assert front_left == pytest.approx((AREA_WIDTH_M / 2, AREA_LENGTH_M / 2), abs=1e-3)
