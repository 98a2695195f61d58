"""The platform's frames on a real UDP socket and a real pseudo-terminal, decoded by the CLI."""

from __future__ import annotations

import asyncio
import itertools
import os
import time
import tty
from collections.abc import Callable
from typing import Any

from bridge import clock
from bridge.links import open_link
from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.geometry import PlatformGeometry
from sim_vehicle.platform.runner import PlatformRunner, Port

RUN_S = 30.0  # the first leg of the line course and half its keyhole turn


def _check_targets(
    decoded: list[dict[str, Any]],
    arrivals: list[float],
    shape_errors: Callable[..., list[float]],
    expect_status: bool,
) -> None:
    summary = decoded[-1]["summary"]
    targets = [m for m in decoded if m.get("msg") == "TARGETS"]
    assert summary["crc_errors"] == summary["bad_headers"] == summary["seq_gaps"] == 0
    assert summary["bytes_discarded"] == 0
    # 20 Hz: one TARGETS per 50 ms of simulated time, the first at t = 0.
    assert abs(len(targets) - RUN_S * 20) <= 1
    assert (summary["messages"]["STATUS"] > 0) == expect_status
    # A rigid shape that turns with the heading: within the 1e-7 deg quantisation.
    assert max(shape_errors(targets, PlatformGeometry())) < 0.02
    turned = [0.0]
    for a, b in itertools.pairwise(targets):
        turned.append(turned[-1] + (b["heading"] - a["heading"] + 180.0) % 360.0 - 180.0)
    assert max(turned) - min(turned) > 120.0  # the keyhole turn at the end of the leg
    if arrivals:  # a datagram per frame, stamped on arrival: 50 ms apart on the clock
        gaps = [b - a for a, b in itertools.pairwise(arrivals)]
        assert all(abs(g - 0.05) < 1e-6 for g in gaps)


def test_udp_capture_decodes_at_20_hz_as_a_rigid_turning_shape(
    decode_cli: Callable[[bytes], list[dict[str, Any]]], shape_errors: Callable[..., list[float]]
) -> None:
    chunks: list[bytes] = []
    arrivals: list[float] = []

    def got(data: bytes, now: float) -> None:
        chunks.append(data)
        arrivals.append(now)

    async def main() -> None:
        rx = await open_link("udp:127.0.0.1:0", name="rx", on_data=got)
        port = rx.local_address
        assert port is not None
        tx = await open_link(f"udpout:127.0.0.1:{port[1]}", name="tx")
        runner = PlatformRunner([Port("heli", tx.send)], course=build_course("line"))
        await runner.run(RUN_S)
        deadline = asyncio.get_running_loop().time() + 1.0
        while (
            len(chunks) < runner.ports[0].frames_sent
            and asyncio.get_running_loop().time() < deadline
        ):
            await asyncio.sleep(0.01)
        await tx.close()
        await rx.close()

    clock.run(main(), speedup=None)
    decoded = decode_cli(b"".join(chunks))
    _check_targets(decoded, arrivals, shape_errors, expect_status=False)


def test_pty_capture_decodes_at_20_hz_as_a_rigid_turning_shape(
    decode_cli: Callable[[bytes], list[dict[str, Any]]], shape_errors: Callable[..., list[float]]
) -> None:
    master, slave = os.openpty()
    tty.setraw(master)
    device = os.ttyname(slave)
    received = bytearray()
    os.set_blocking(master, False)

    def readable() -> None:
        try:
            data = os.read(master, 65536)
        except BlockingIOError:
            return
        received.extend(data)

    async def main() -> None:
        loop = asyncio.get_running_loop()
        loop.add_reader(master, readable)
        link = await open_link(f"serial:{device}:57600", name="pty")
        runner = PlatformRunner([Port("gs", link.send)], course=build_course("line"))
        await runner.run(RUN_S)
        deadline = time.monotonic() + 5.0
        while len(received) < runner.downlinks[0].stats.bytes_in and time.monotonic() < deadline:
            await asyncio.sleep(0.001)
        loop.remove_reader(master)
        await link.close()

    try:
        clock.run(main(), speedup=None)
    finally:
        os.close(master)
        os.close(slave)
    decoded = decode_cli(bytes(received))
    _check_targets(decoded, [], shape_errors, expect_status=True)
