"""Subscriptions: bounded, non-blocking, filtered, and they end cleanly."""

from __future__ import annotations

import asyncio

import pytest
from link_helpers import wait_for

from bridge.station.station import LinkEvent, LinkSpec, RawChunk, Station, Subscription


def chunk(k: int, link: str = "a") -> RawChunk:
    return RawChunk(link, float(k), bytes([k % 256]))


async def test_two_readers_share_one_subscription() -> None:
    sub = Subscription("s", maxsize=100)
    got: list[float] = []

    async def reader() -> None:
        async for ev in sub:
            got.append(ev.t)

    tasks = [asyncio.create_task(reader()) for _ in range(2)]
    await asyncio.sleep(0)
    for k in range(10):
        sub.offer(chunk(k))
        await asyncio.sleep(0)
    await wait_for(lambda: len(got) == 10)
    sub.close()
    await asyncio.wait_for(asyncio.gather(*tasks), 10)
    assert sorted(got) == [float(k) for k in range(10)]
    assert sub.delivered == 10 and sub.dropped == 0


async def test_close_keeps_queued_events_readable() -> None:
    sub = Subscription("s", maxsize=3)
    for k in range(5):
        sub.offer(chunk(k))
    sub.close()
    sub.offer(chunk(99))  # after close: ignored, not counted
    assert [ev.t async for ev in sub] == [2.0, 3.0, 4.0]
    assert sub.dropped == 2
    with pytest.raises(StopAsyncIteration):
        await sub.get()


async def test_filters_by_kind_and_link() -> None:
    sub = Subscription("s", kinds=[LinkEvent], links=["b"])
    sub.offer(chunk(1, "b"))
    sub.offer(LinkEvent("a", 0.0, "up"))
    sub.offer(LinkEvent("b", 0.0, "up"))
    assert [(e.link, type(e).__name__) for e in sub.drain()] == [("b", "LinkEvent")]
    assert sub.get_nowait() is None
    with pytest.raises(ValueError, match="maxsize"):
        Subscription("s", maxsize=0)


async def test_station_stop_ends_subscriptions_and_closing_one_unsubscribes() -> None:
    station = Station([LinkSpec("a", "memory:q", "raw")])
    keep = station.subscribe("keep")
    gone = station.subscribe("gone")
    gone.close()
    assert station.subscriptions == (keep,)
    assert [s.name for s in station.subscriptions] == ["keep"]
    assert [s.name for s in station.specs] == ["a"]
    async with station:
        station.feed("a", b"xy", t=1.5)
    events = [e async for e in keep]
    assert any(isinstance(e, RawChunk) and e.data == b"xy" and e.t == 1.5 for e in events)
    assert gone.qsize == 0
