"""The serial backend: pyserial opens and configures the port, the event loop reads it.

No threads: the port's file descriptor is non-blocking and watched with ``loop.add_reader``
(and ``add_writer`` while a write is pending). A pseudo-terminal works as a serial line.

A port that disappears is noticed two ways: a read error or end of file (a USB adapter
unplugged, a pty whose other side closed), and a watchdog that checks every
``watch_interval_s`` that the device path still names the device that is open (a symlink
removed, or re-pointed to another device). The Link then reopens the path with back-off.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
from typing import Final

import serial

from bridge.links.base import Backend, Sink
from bridge.links.url import LinkUrl

READ_SIZE: Final = 65536
WRITE_LIMIT: Final = 64 * 1024


class SerialBackend(Backend):
    """A serial device (or pty) at a baud rate, 8N1, no flow control."""

    def __init__(self, url: LinkUrl, watch_interval_s: float = 1.0) -> None:
        assert url.device is not None and url.baud is not None
        self.device = url.device
        self.baud = url.baud
        self._rate: int = url.baud
        self._watch_s = watch_interval_s
        self._port: serial.Serial | None = None
        self._fd = -1
        self._rdev = -1
        self._pending = bytearray()
        self._sink: Sink | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._watch: asyncio.TimerHandle | None = None

    async def open(self, sink: Sink) -> None:
        self._loop = asyncio.get_running_loop()
        self._sink = sink
        port = serial.Serial(port=self.device, baudrate=self._rate, timeout=0, write_timeout=0)
        self._port = port
        self._fd = port.fileno()
        os.set_blocking(self._fd, False)
        self._rdev = os.fstat(self._fd).st_rdev
        self._pending.clear()
        self._loop.add_reader(self._fd, self._readable)
        self._watch = self._loop.call_later(self._watch_s, self._check_path)

    def _readable(self) -> None:
        try:
            data = os.read(self._fd, READ_SIZE)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            self._fail(exc.strerror or "read error")
            return
        if not data:
            self._fail("end of file (device closed)")
            return
        assert self._sink is not None
        self._sink.received(data)

    def _check_path(self) -> None:
        self._watch = None
        if self._port is None:
            return
        try:
            same = os.stat(self.device).st_rdev == self._rdev
        except OSError:
            self._fail(f"device {self.device} removed")
            return
        if not same:
            self._fail(f"device {self.device} replaced")
            return
        assert self._loop is not None
        self._watch = self._loop.call_later(self._watch_s, self._check_path)

    def _fail(self, reason: str) -> None:
        sink = self._sink
        self.close()
        if sink is not None:
            sink.lost(reason)

    def write(self, data: bytes) -> bool:
        if self._port is None:
            return False
        if self._pending:
            if len(self._pending) + len(data) > WRITE_LIMIT:
                return False
            self._pending += data
            return True
        try:
            n = os.write(self._fd, data)
        except (BlockingIOError, InterruptedError):
            n = 0
        except OSError as exc:
            self._fail(exc.strerror or "write error")
            return False
        if n < len(data):
            self._pending += data[n:]
            assert self._loop is not None
            self._loop.add_writer(self._fd, self._writable)
        return True

    def _writable(self) -> None:
        try:
            n = os.write(self._fd, self._pending)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            self._fail(exc.strerror or "write error")
            return
        del self._pending[:n]
        if not self._pending and self._loop is not None:
            self._loop.remove_writer(self._fd)

    def close(self) -> None:
        port, self._port = self._port, None
        if self._watch is not None:
            self._watch.cancel()
            self._watch = None
        if port is None:
            return
        if self._loop is not None and not self._loop.is_closed():
            self._loop.remove_reader(self._fd)
            self._loop.remove_writer(self._fd)
        self._pending.clear()
        # A device that is already gone may fail to close; nothing is lost by that.
        with contextlib.suppress(OSError, serial.SerialException):
            port.close()
        self._fd = -1
