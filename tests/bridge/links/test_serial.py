"""The serial backend over real pseudo-terminals, including a device that goes and comes back."""

from __future__ import annotations

import asyncio
import os
from collections.abc import Callable
from pathlib import Path

import pytest
from link_helpers import FAST, Pty, Recorder, wait_for

from bridge.links import LinkOpenError, open_link


async def read_master(pty: Pty, n: int) -> bytes:
    """Read n bytes from the master side without blocking the loop."""
    loop = asyncio.get_running_loop()
    os.set_blocking(pty.master, False)
    out = b""
    deadline = loop.time() + 10
    while len(out) < n and loop.time() < deadline:
        try:
            out += os.read(pty.master, n - len(out))
        except BlockingIOError:
            await asyncio.sleep(0.005)
    return out


async def test_pty_as_serial_line(make_pty: Callable[[], Pty], recorder: Recorder) -> None:
    pty = make_pty()
    link = await open_link(
        f"serial:{pty.path}:57600", name="radio", on_data=recorder.data, on_event=recorder.event
    )
    try:
        assert link.baud == 57600
        assert link.transmission_time_s(57) == pytest.approx(57 * 10 / 57600)
        payload = bytes(range(256)) * 4  # raw mode: every byte value passes untouched
        os.write(pty.master, payload)
        await wait_for(lambda: recorder.received == payload)
        assert link.send(b"\x00\x01\x02\r\n\xff")
        assert await read_master(pty, 6) == b"\x00\x01\x02\r\n\xff"
        assert recorder.kinds() == ["up"]
    finally:
        await link.close()


async def test_bare_device_path_takes_the_baud_argument(make_pty: Callable[[], Pty]) -> None:
    pty = make_pty()
    link = await open_link(pty.path, baud=115200)
    try:
        assert link.baud == 115200 and link.url.kind == "serial"
    finally:
        await link.close()


async def test_missing_device_at_first_open(tmp_path: Path) -> None:
    with pytest.raises(LinkOpenError) as info:
        await open_link(f"serial:{tmp_path / 'ttyNONE'}:57600", name="platform")
    assert "\n" not in str(info.value) and "ttyNONE" in str(info.value)


async def test_removed_and_recreated_device_is_reopened(
    make_pty: Callable[[], Pty], recorder: Recorder, tmp_path: Path
) -> None:
    first = make_pty()
    path = tmp_path / "ttyRADIO"
    path.symlink_to(first.path)
    link = await open_link(
        str(path),
        on_data=recorder.data,
        on_event=recorder.event,
        backoff=FAST,
        serial_watch_s=0.05,
    )
    try:
        os.write(first.master, b"before")
        await wait_for(lambda: recorder.received == b"before")
        # Unplug: the device path goes away and the old device dies.
        path.unlink()
        first.close()
        await wait_for(lambda: "down" in recorder.kinds())
        await wait_for(lambda: recorder.kinds().count("error") >= 2)  # retries meet no device
        assert not link.is_up and not link.send(b"lost")
        # Plug in again: a new device at the same path.
        second = make_pty()
        path.symlink_to(second.path)
        await wait_for(lambda: recorder.kinds().count("up") == 2)
        os.write(second.master, b"after")
        await wait_for(lambda: recorder.received == b"beforeafter")
        kinds = recorder.kinds()
        assert kinds[0] == "up" and "reconnecting" in kinds
        assert kinds.index("down") < kinds.index("reconnecting") < len(kinds) - 1
        assert link.counters.downs == 1 and link.counters.ups == 2
    finally:
        await link.close()


async def test_path_repointed_while_old_device_lives(
    make_pty: Callable[[], Pty], recorder: Recorder, tmp_path: Path
) -> None:
    first, second = make_pty(), make_pty()
    path = tmp_path / "ttyX"
    path.symlink_to(first.path)
    link = await open_link(
        str(path), on_event=recorder.event, on_data=recorder.data, backoff=FAST, serial_watch_s=0.05
    )
    try:
        path.unlink()
        path.symlink_to(second.path)
        await wait_for(lambda: recorder.kinds().count("up") == 2)
        assert any("replaced" in e.detail for e in recorder.events if e.kind == "down")
        os.write(second.master, b"new")
        await wait_for(lambda: recorder.received == b"new")
    finally:
        await link.close()
