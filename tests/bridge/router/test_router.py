"""The router on real UDP sockets: pymavlink clients as the vehicle and the ground stations.

Absence is shown by order, not by waiting: after the message that must not arrive, a marker
that must arrive is sent along the same path, and the client checks what came before it.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from router_peers import Peer, counted, kind, routed, types_from

from bridge.router.endpoint import parse_endpoint
from bridge.router.router import Router
from bridge.station.station import Station

M = mavlink


@pytest.fixture
async def rig() -> AsyncIterator[tuple[Station, Router, dict[str, Peer]]]:
    peers = {"qgc": Peer(255, 190), "mp": Peer(254, 1), "view": Peer(253, 1), "ro": Peer(252, 1)}
    urls = {
        "qgc": "udpout:127.0.0.1:{}",
        "mp": "udpout:127.0.0.1:{}",
        "view": "udpout:127.0.0.1:{}?types=HEARTBEAT",
        "ro": "udpout:127.0.0.1:{}?readonly=1",
    }
    specs = [parse_endpoint(urls[n].format(p.port), n) for n, p in peers.items()]
    async with routed(peers, specs) as rig:
        yield rig


async def test_vehicle_traffic_reaches_every_endpoint_by_its_filter(rig: Any) -> None:
    station, router, peers = rig
    heli = peers["heli"]
    heli.send(
        heli.mav.global_position_int_encode(1000, 473977000, 85365000, 500000, 10000, 0, 0, 0, 0)
    )
    heli.heartbeat(M.MAV_TYPE_HELICOPTER)
    for name in ("qgc", "mp", "ro"):
        got = await peers[name].until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
        assert types_from(got, 1) == ["GLOBAL_POSITION_INT", "HEARTBEAT"]
    got = await peers["view"].until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
    assert types_from(got, 1) == ["HEARTBEAT"]  # types=HEARTBEAT: no position
    assert router.counts["view", "filtered"] >= 1
    assert station.stats()["qgc"].sent >= 2


async def test_an_answer_goes_only_to_the_ground_station_it_is_addressed_to(rig: Any) -> None:
    _, _, peers = rig
    heli = peers["heli"]
    heli.send(heli.mav.command_ack_encode(M.MAV_CMD_DO_SET_MODE, 0, 0, 0, 254, 1))
    heli.heartbeat(M.MAV_TYPE_HELICOPTER)
    got = await peers["mp"].until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
    assert types_from(got, 1) == ["COMMAND_ACK", "HEARTBEAT"]
    got = await peers["qgc"].until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
    assert types_from(got, 1) == ["HEARTBEAT"]


async def test_a_broadcast_from_an_endpoint_goes_everywhere_but_back(rig: Any) -> None:
    _, _, peers = rig
    qgc = peers["qgc"]
    qgc.send(qgc.mav.statustext_encode(M.MAV_SEVERITY_INFO, b"hello from qgc"))
    got = await peers["heli"].until(kind("STATUSTEXT"))
    assert got[-1].get_srcSystem() == 255
    assert (await peers["mp"].until(kind("STATUSTEXT")))[-1].text == "hello from qgc"
    peers["heli"].heartbeat(M.MAV_TYPE_HELICOPTER)  # the marker: qgc hears it, not its own text
    got = await qgc.until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
    assert "STATUSTEXT" not in [m.get_type() for m in got]


async def test_a_command_reaches_the_vehicle_and_one_for_deckhand_stays(rig: Any) -> None:
    _, router, peers = rig
    mp, heli = peers["mp"], peers["heli"]
    mp.send(mp.mav.command_long_encode(255, 190, M.MAV_CMD_REQUEST_MESSAGE, 0, 0, 0, 0, 0, 0, 0, 0))
    mp.send(mp.mav.param_request_list_encode(1, 1))
    got = await heli.until(kind("PARAM_REQUEST_LIST"))
    assert "COMMAND_LONG" not in types_from(got, 254)  # the one for 255/190 stayed here
    got = await peers["qgc"].until(kind("COMMAND_LONG"))  # the endpoint with 255/190 has it
    assert got[-1].target_component == 190
    assert router.counts["mp", "to_vehicle"] >= 2  # its heartbeat and the request


async def test_a_read_only_endpoint_is_dropped_and_counted(rig: Any) -> None:
    station, router, peers = rig
    ro, mp, heli = peers["ro"], peers["mp"], peers["heli"]
    before = station.stats()["ro"].refused
    ro.send(ro.mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 6, 0, 0, 0, 0, 0))
    ro.send(ro.mav.statustext_encode(M.MAV_SEVERITY_INFO, b"ro"))
    await counted(router, "ro", "from", 3)  # its heartbeat, the command, the text
    mp.send(mp.mav.statustext_encode(M.MAV_SEVERITY_INFO, b"marker"))
    got = await heli.until(kind("STATUSTEXT"))
    assert 252 not in [m.get_srcSystem() for m in got] and got[-1].text == "marker"
    assert station.stats()["ro"].refused == before + 2
    assert "refused 3" in station.stats()["ro"].line()
