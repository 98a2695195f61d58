"""End-to-end latency: a TARGETS frame written into a serial line to the set-point leaving on UDP.

    python benchmarks/latency.py            # 3000 frames at 50 Hz
    python benchmarks/latency.py --quick    # 300 frames: a CI-size run, figures not judged

The platform side is a pseudo-terminal: a child process (its own interpreter lock, as the
platform's controller is another machine) writes each 57-byte TARGETS frame into the pty's
master, then waits on a loopback UDP socket for the SET_POSITION_TARGET_GLOBAL_INT it causes.
This process runs the real ``Station`` (a ``serial:`` link on the pty's slave, a ``udpout:``
vehicle link to the child's socket) and, on a station subscription as the pilot has it, the
guidance that turns each frame into a set-point: ``Guidance.accept`` (jump gate, link
timing), ``Guidance.setpoint`` (prediction to the moment of effect) and
``bridge.pilot.mavlink_side.encode_setpoint``, sent with ``station.send``. The pilot steps a
whole mission in between (``bridge.pilot.pilot``), which has no way to run guidance alone yet; the
station-subscription path measured here is the one the pilot's set-points take.

Latency is from just before the frame's ``write()`` (so the write itself is counted) to the
datagram's arrival, on CLOCK_MONOTONIC in the child. The pty moves bytes instantly, so the
figure is the software's share; it is printed beside the frame's own transmission time at
57,600 baud (57 x 10 bits = 9.9 ms): the median must stay under a tenth of that, the 99th
percentile under all of it. Frames come at ``--rate`` Hz (50, faster than the platform's 20,
to keep the run short); a frame without a set-point within 100 ms counts as lost.
"""

from __future__ import annotations

import argparse
import asyncio
import math
import multiprocessing
import os
import socket
import statistics
import sys
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance import Guidance
from bridge.guidance.track import TARGETS_WIRE_BYTES, transmission_time_s
from bridge.pilot.mavlink_side import encode_setpoint, pack_next
from bridge.station.station import LinkSpec, PlatformMessage, Station
from protocol import Targets, encode
from protocol.geodesy import body_to_ned, local_point

BAUD = 57600
TIMEOUT_S = 0.1
ORIGIN = (32.0356, 118.8146)
OFFSETS = tuple((f, r) for f in (6.0, 2.0, -2.0, -6.0) for r in (-1.5, 1.5))
SPEED_M_S, TURN_DEG_S = 2.0, 3.0


def targets(k: int, period_s: float) -> Targets:
    """Frame ``k`` of a platform going at 2 m/s while turning slowly."""
    t = k * period_s
    heading = (TURN_DEG_S * t) % 360.0
    dist = SPEED_M_S * t
    north, east = dist * 0.9, dist * 0.1  # near enough for the jump gate: moved <= 2 m/s
    alat, alon = local_point(ORIGIN[0], ORIGIN[1], north, east)
    pts = tuple(local_point(alat, alon, *body_to_ned(f, r, heading)) for f, r in OFFSETS)
    vn, ve = SPEED_M_S * 0.9, SPEED_M_S * 0.1
    return Targets(pts, vn, ve, heading, k & 0xFF)


# --- the child: platform writer and vehicle-side receiver ---------------------------------


def platform_side(
    master: int, sock: socket.socket, n: int, rate_hz: float, out: Connection
) -> None:
    period = 1.0 / rate_hz
    sock.settimeout(TIMEOUT_S)
    lat: list[float] = []
    lost = 0
    start = time.monotonic()
    for k in range(n):
        frame = encode(targets(k, period), k & 0xFF)
        t0 = time.monotonic_ns()
        os.write(master, frame)
        try:
            sock.recv(1024)
            lat.append((time.monotonic_ns() - t0) / 1e6)
        except TimeoutError:
            lost += 1
        _drain(sock)
        pause = start + (k + 1) * period - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    out.send((lat, lost))
    out.close()


def _drain(sock: socket.socket) -> None:
    sock.setblocking(False)
    try:
        while True:
            sock.recv(1024)
    except BlockingIOError:
        pass
    finally:
        sock.settimeout(TIMEOUT_S)


# --- this process: the station and guidance ------------------------------------------------


class GuidanceConsumer:
    """What the pilot does per TARGETS frame: gate, predict, encode, send on the vehicle link."""

    def __init__(self, station: Station) -> None:
        self.station = station
        self.guidance = Guidance(offsets=OFFSETS)
        self.mav = mavlink.MAVLink(None, 255, 190)
        self.sent = 0
        self.sub = station.subscribe("guidance", maxsize=4096, kinds=[PlatformMessage],
                                     links=["platform"])  # fmt: skip

    async def run(self) -> None:
        while True:
            try:
                event = await self.sub.get()
            except StopAsyncIteration:
                return
            for ev in (event, *self.sub.drain()):
                self.on_event(ev)

    def on_event(self, ev: object) -> None:
        if not isinstance(ev, PlatformMessage) or not isinstance(ev.msg, Targets):
            return
        g = self.guidance
        if not g.accept(ev.msg, ev.t, TARGETS_WIRE_BYTES).accepted:
            return
        now = self.station.now()
        sp = g.setpoint(1, 0.5, 10.3, now)
        msg = encode_setpoint(self.mav, sp, "ardupilot", 1, 1, round(now * 1000))
        if self.station.send("vehicle", pack_next(msg, self.mav)):
            self.sent += 1


async def station_side(slave_path: str, port: int, done: Connection) -> int:
    specs = [LinkSpec("platform", f"serial:{slave_path}:{BAUD}", "platform"),
             LinkSpec("vehicle", f"udpout:127.0.0.1:{port}", "vehicle")]  # fmt: skip
    async with Station(specs) as station:
        consumer = GuidanceConsumer(station)
        task = asyncio.get_running_loop().create_task(consumer.run())
        ready = asyncio.Event()
        asyncio.get_running_loop().add_reader(done.fileno(), ready.set)
        await ready.wait()
        asyncio.get_running_loop().remove_reader(done.fileno())
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
        return consumer.sent


@dataclass(frozen=True, slots=True)
class Result:
    latencies_ms: list[float]
    lost: int
    sent: int

    def median_ms(self) -> float:
        return statistics.median(self.latencies_ms)

    def p99_ms(self) -> float:
        xs = sorted(self.latencies_ms)
        return xs[min(len(xs) - 1, math.ceil(0.99 * len(xs)) - 1)]


def measure(n: int, rate_hz: float) -> Result:
    master, slave = os.openpty()
    slave_path = os.ttyname(slave)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    parent_end, child_end = multiprocessing.get_context("fork").Pipe()
    child = multiprocessing.get_context("fork").Process(
        target=_child, args=(master, sock, n, rate_hz, child_end), daemon=True
    )
    try:
        sent = asyncio.run(_run_station(slave_path, port, parent_end, child))
        lat, lost = parent_end.recv()
    finally:
        child.join(5)
        for fd in (master, slave):
            os.close(fd)
        sock.close()
    return Result(lat, lost, sent)


def _child(master: int, sock: socket.socket, n: int, rate_hz: float, out: Connection) -> None:
    time.sleep(0.5)  # let the station open its links
    platform_side(master, sock, n, rate_hz, out)


async def _run_station(slave_path: str, port: int, pipe: Connection,
                       child: multiprocessing.process.BaseProcess) -> int:  # fmt: skip
    task = asyncio.create_task(station_side(slave_path, port, pipe))
    await asyncio.sleep(0.05)
    child.start()
    return await task


def report(r: Result, quick: bool) -> bool:
    frame_ms = transmission_time_s(TARGETS_WIRE_BYTES, BAUD) * 1000.0
    med, p99 = r.median_ms(), r.p99_ms()
    ok = med < frame_ms / 10.0 and p99 < frame_ms
    print("end-to-end latency: TARGETS into a pty serial line -> Station -> guidance -> "
          "SET_POSITION_TARGET_GLOBAL_INT on UDP")  # fmt: skip
    print(f"  frames: {len(r.latencies_ms) + r.lost} (set-points {len(r.latencies_ms)}, "
          f"lost {r.lost}, sent by guidance {r.sent})")  # fmt: skip
    print(f"  57-byte frame at {BAUD} baud: {frame_ms:.2f} ms on the wire")
    print(f"  software median {med:.3f} ms = {med / frame_ms:.3f} of the frame (limit 0.1)")
    print(f"  software p99    {p99:.3f} ms = {p99 / frame_ms:.3f} of the frame (limit 1.0)")
    print(f"  max {max(r.latencies_ms):.3f} ms")
    verdict = "within limits" if ok else "OVER THE LIMITS"
    print(f"  {verdict}" + (" (quick run: not judged)" if quick else ""))
    return ok


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="300 frames; figures printed, not judged")
    p.add_argument("-n", type=int, default=None, help="frames (default 3000, quick 300)")
    p.add_argument("--rate", type=float, default=50.0, help="frames per second (default 50)")
    args = p.parse_args(argv)
    n = args.n or (300 if args.quick else 3000)
    if n < 1 or not 0 < args.rate <= 1000:
        p.error("need -n >= 1 and 0 < --rate <= 1000")
    r = measure(n, args.rate)
    if not r.latencies_ms:
        print("latency: error: no set-point came back", file=sys.stderr)
        return 1
    ok = report(r, args.quick)
    return 0 if ok or args.quick else 1


if __name__ == "__main__":
    sys.exit(main())
