"""``Station.send_platform``: one sequence counter per platform link, over real UDP sockets."""

from __future__ import annotations

import asyncio

import pytest

from bridge.links import make_link, parse_link_url
from bridge.station.station import LinkSpec, Station
from protocol import Decoder, Survey, Targets

OFFSETS = tuple((float(k), 1.0) for k in range(1, 9))


def test_every_sender_on_a_link_draws_from_its_one_counter_and_links_count_apart() -> None:
    async def main() -> tuple[list[int | None], list[tuple[str, int]]]:
        station = Station(
            [LinkSpec("a", "udp:127.0.0.1:0", "platform"),
             LinkSpec("b", "udp:127.0.0.1:0", "platform")], silence_s=None,
        )  # fmt: skip
        await station.start()
        heard: list[tuple[str, int]] = []
        got = asyncio.Event()
        peers = []
        try:
            seqs: list[int | None] = [station.send_platform("a", Survey(1, OFFSETS))]
            for name in ("a", "b"):  # a peer on each: the station answers whoever spoke first
                port = station.links[name].local_address[1]  # type: ignore[index]
                peer = make_link(parse_link_url(f"udpout:127.0.0.1:{port}"), name=f"peer-{name}")
                decoder = Decoder()

                def on_data(data: bytes, _t: float, name: str = name, d: Decoder = decoder) -> None:
                    heard.extend((name, m.seq) for m in d.feed(data))
                    if len(heard) == 5:
                        got.set()

                peer.on_data = on_data
                await peer.open()
                peers.append(peer)
                peer.send(b"hello")
            while station.link_stats("b").bytes_in < 5:
                await asyncio.sleep(0.01)
            seqs += [
                station.send_platform("a", Survey(2, OFFSETS)),
                station.send_platform("b", Survey(3, OFFSETS)),
                station.send_platform("a", Targets(((0.0, 0.0),) * 8, 0.0, 0.0, 0.0)),
                station.send_platform("b", Survey(4, OFFSETS)),
                station.send_platform("a", Survey(5, OFFSETS)),
            ]
            await asyncio.wait_for(got.wait(), 10)
        finally:
            for peer in peers:
                await peer.close()
            await station.stop()
        return seqs, heard

    seqs, heard = asyncio.run(main())
    assert seqs == [None, 0, 0, 1, 1, 2]  # no peer yet: not sent, and no seq spent
    assert sorted(heard) == [("a", 0), ("a", 1), ("a", 2), ("b", 0), ("b", 1)]


def test_send_platform_refuses_a_link_that_is_not_a_platform_link() -> None:
    station = Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")])
    with pytest.raises(ValueError, match="not a platform link"):
        station.send_platform("heli", Survey(1, OFFSETS))
