"""Signing per link through the router, with pymavlink clients on loopback UDP.

The helicopter signs with its key and takes only what verifies against it; one ground station
is unsigned (``qgc``), one signs with a key of its own (``sec``, ``key=FILE``). Every client
that has a key parses with it and refuses what does not verify, so a message it receives is a
message signed with its key.
"""

from __future__ import annotations

import hashlib
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from router_peers import Peer, kind, routed, types_from

from bridge.router.endpoint import EndpointError, OutConfig, endpoints_of, parse_endpoint
from bridge.router.router import VEHICLE_LINK_ID, Router
from bridge.router.signer import FrameSigner
from bridge.signing import sign_outgoing
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import Station

M = mavlink
HELI_KEY = hashlib.sha256(b"the helicopter's radio key").digest()
SEC_KEY = hashlib.sha256(b"the safety pilot's key").digest()
OTHER_KEY = hashlib.sha256(b"someone else's key").digest()
HELI_HB = kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER)


@pytest.fixture
async def rig(tmp_path: Path) -> AsyncIterator[tuple[Station, Router, dict[str, Peer]]]:
    key_file = tmp_path / "sec.key"
    key_file.write_text(SEC_KEY.hex())
    peers = {"qgc": Peer(255, 190), "sec": Peer(254, 1, key=SEC_KEY)}
    specs = [
        parse_endpoint(f"udpout:127.0.0.1:{peers['qgc'].port}", "qgc"),
        parse_endpoint(f"udpout:127.0.0.1:{peers['sec'].port}?key={key_file}", "sec"),
    ]
    async with routed(peers, specs, heli_key=HELI_KEY) as rig:
        yield rig


async def test_a_signed_endpoint_gets_the_vehicle_signed_with_its_own_key(rig: Any) -> None:
    _, _, peers = rig
    heli = peers["heli"]
    heli.send(heli.mav.attitude_encode(1000, 0.1, 0.2, 0.3, 0, 0, 0))
    heli.heartbeat(M.MAV_TYPE_HELICOPTER)
    got = await peers["sec"].until(HELI_HB)
    assert types_from(got, 1) == ["ATTITUDE", "HEARTBEAT"]
    assert all(m.get_header().incompat_flags & 1 for m in got)
    assert peers["sec"].reader.signing.goodsig_count >= 3  # with the heartbeats before
    assert peers["sec"].refused == 0
    got = await peers["qgc"].until(HELI_HB)  # the unsigned one: as the helicopter sent it
    assert types_from(got, 1) == ["ATTITUDE", "HEARTBEAT"]


async def test_an_unsigned_endpoint_reaches_the_vehicle_signed_with_its_key(rig: Any) -> None:
    station, _, peers = rig
    qgc, heli = peers["qgc"], peers["heli"]
    qgc.send(qgc.mav.param_request_list_encode(1, 1))
    got = await heli.until(kind("PARAM_REQUEST_LIST"))
    assert got[-1].get_srcSystem() == 255
    assert got[-1].get_signed() and got[-1].get_link_id() == VEHICLE_LINK_ID
    assert heli.reader.signing.goodsig_count >= 1 and heli.refused == 0
    assert station.stats()["qgc"].signature_refused == 0


async def test_a_signed_endpoint_sending_unsigned_or_another_key_is_dropped(rig: Any) -> None:
    station, router, peers = rig
    sec, heli = peers["sec"], peers["heli"]
    land = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
    unsigned = M.MAVLink(None, 254, 1)
    other = M.MAVLink(None, 254, 1)
    sign_outgoing(other, OTHER_KEY)
    for mav in (unsigned, other):  # from the signed ground station's own address
        sec.sock.sendto(land.pack(mav), sec.to)
    sec.send(sec.mav.param_request_read_encode(1, 1, b"FOLL_SYSID", -1))  # the marker
    got = await heli.until(kind("PARAM_REQUEST_READ"))
    assert "COMMAND_LONG" not in types_from(got, 254)
    assert station.stats()["sec"].signature_refused == 2
    assert "badsig 2" in station.stats()["sec"].line()
    assert router.counts["sec", "from"] == 2  # its heartbeat and the marker


async def test_endpoint_signed_frames_verify_and_another_key_does_not() -> None:
    signer = FrameSigner(SEC_KEY, link_id=3)
    sender = M.MAVLink(None, 7, 1)
    for frame in (
        sender.heartbeat_encode(2, 3, 0, 0, 4).pack(sender),
        sender.heartbeat_encode(2, 3, 0, 0, 4).pack(sender, force_mavlink1=True),
    ):
        signed = signer.sign(frame)
        assert signed is not None
        good, bad = MavlinkParser(), MavlinkParser()
        good.require_signing(SEC_KEY)
        bad.require_signing(OTHER_KEY)
        (msg,) = good.feed(signed)
        assert msg.get_srcSystem() == 7 and msg.get_type() == "HEARTBEAT"
        assert bad.feed(signed) == [] and bad.stats.badsig_rejected == 1
    assert signer.sign(b"\xfd\x09") is None


def test_a_missing_key_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(EndpointError, match="cannot read signing key"):
        parse_endpoint(f"udpout:127.0.0.1:14550?key={tmp_path / 'none.key'}", "out1")
    spec = parse_endpoint("udpout:127.0.0.1:14550", "out1", key_file=None)
    assert spec.signing_key is None


def test_an_out_table_names_its_key_file(tmp_path: Path) -> None:
    key_file = tmp_path / "mp.key"
    key_file.write_text("a passphrase for mission planner\n")
    (spec,) = endpoints_of((OutConfig("udpout:127.0.0.1:14550", "mp", str(key_file)),))
    assert spec.signing_key == hashlib.sha256(b"a passphrase for mission planner").digest()
    assert "signing_key" not in repr(spec) and spec.name == "mp"


def test_endpoint_keys_from_the_file_and_the_command_line(tmp_path: Path) -> None:
    import argparse

    from bridge.config import ConfigError, config_from_args, config_from_dict, load_config, to_toml
    from gcs.commands import bridge as bridge_command

    key_file = tmp_path / "qgc.key"
    key_file.write_text(SEC_KEY.hex())
    table = {"url": "udpout:127.0.0.1:14550", "name": "qgc", "signing_key": str(key_file)}
    config = config_from_dict({"out": [table]})
    assert config.endpoints()[0].signing_key == SEC_KEY
    path = tmp_path / "deckhand.toml"
    path.write_text(to_toml(config))
    assert load_config(path) == config
    with pytest.raises(ConfigError, match="cannot read signing key"):
        config_from_dict({"out": [{**table, "signing_key": str(tmp_path / "none.key")}]})
    p = argparse.ArgumentParser()
    bridge_command.add_arguments(p)
    args = p.parse_args([
        "--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0",
        "--out", f"udpout:127.0.0.1:14550?key={key_file}", "--out", "udpout:127.0.0.1:14551",
    ])  # fmt: skip
    rc = bridge_command.runtime_config(args, config_from_args(args))
    assert [e.signing_key for e in rc.endpoints] == [SEC_KEY, None]


def test_the_bridge_signs_to_the_vehicle_with_its_key_and_to_keyed_endpoints(
    tmp_path: Path,
) -> None:
    import argparse

    from bridge.config import config_from_args
    from gcs.commands import bridge as bridge_command
    from gcs.runtime.core import build_runtime
    from gcs.storage.db import open_database

    (tmp_path / "heli.key").write_text(HELI_KEY.hex())
    (tmp_path / "sec.key").write_text(SEC_KEY.hex())
    p = argparse.ArgumentParser()
    bridge_command.add_arguments(p)
    argv = ["--platform", "udp:127.0.0.1:0", "--vehicle", "udp:127.0.0.1:0",
            "--out", f"udpout:127.0.0.1:14550?name=sec&key={tmp_path / 'sec.key'}",
            "--out", "udpout:127.0.0.1:14551?name=qgc"]  # fmt: skip
    for signed, expected in (([], {"sec"}), (["--signing-key"], {"sec", "vehicle"})):
        extra = [*signed, str(tmp_path / "heli.key")] if signed else []
        args = p.parse_args(argv + extra)
        engine = open_database(f"sqlite:///{tmp_path / f'run{len(expected)}.sqlite'}")
        rt = build_runtime(bridge_command.runtime_config(args, config_from_args(args)), engine)
        assert rt.router is not None
        vehicle = next(s.name for s in rt.station.specs if s.role == "vehicle")
        assert rt.router.signed_links == {vehicle if n == "vehicle" else n for n in expected}
        sec, qgc = rt.station.decoder("sec"), rt.station.decoder("qgc")
        assert isinstance(sec, MavlinkParser) and isinstance(qgc, MavlinkParser)
        assert sec.signing and not qgc.signing
        engine.dispose()
