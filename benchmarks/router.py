"""The router's costs: one vehicle link to four endpoints, against a bare asyncio UDP forwarder.

    python benchmarks/router.py [--seconds S]

Each forwarder runs in a subprocess: ``deckhand`` is the station with a vehicle link
(``udp:`` listen) and four ``udpout:`` endpoints, the router between them (decoded once, routed
by mavlink-router's rules, written as it came); ``bare`` is an asyncio datagram protocol that
writes every datagram it gets to the same four ports, nothing decoded. This process is the
helicopter (TIMESYNC messages carrying their send time, one per datagram) and the four ground
stations (one thread reading the sockets).

1. Nominal load: 50 messages/s from the helicopter (a telemetry stream on a 57,600 baud radio)
   for S seconds: the forwarder's CPU time (user + system, from /proc) as a share of one core
   (target: under 5% for deckhand), and the latency added per hop (send to receive, median and
   99th percentile over the four endpoints).
2. Throughput: one second each at 500, 1,000, 2,000... messages/s; the highest rate that
   reaches all four endpoints with 99% delivered (UDP drops what a forwarder cannot read in
   time).

mavlink-router publishes no such figures that we found; MAVROS's router measures 2-3 million
messages/s routed in a micro-benchmark without sockets (mavlink/mavros pull request 2256),
which is the C++ routing decision alone, not a forwarder.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import select
import socket
import statistics
import struct
import subprocess
import sys
import threading
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

ENDPOINTS = 4
NOMINAL_HZ = 50.0
RATES = (500, 1000, 2000, 4000, 8000, 16000)
SUSTAINED = 0.99  # delivered share for a rate to count as sustained


async def serve_deckhand(vehicle_port: int, ports: list[int]) -> None:
    from bridge.router.endpoint import parse_endpoint
    from bridge.router.router import Router
    from bridge.station.link_spec import LinkSpec
    from bridge.station.station import Station

    specs = [parse_endpoint(f"udpout:127.0.0.1:{p}", f"out{i + 1}") for i, p in enumerate(ports)]
    links = [LinkSpec("vehicle", f"udp:127.0.0.1:{vehicle_port}", "vehicle")]
    station = Station(links + [LinkSpec(s.name, s.url, "endpoint") for s in specs], silence_s=None)
    router = Router(station, "vehicle", specs)
    await station.start()
    router.start()
    await _until_stdin_closes()
    await router.stop()
    await station.stop()


async def serve_bare(vehicle_port: int, ports: list[int]) -> None:
    class Forward(asyncio.DatagramProtocol):
        def connection_made(self, transport: asyncio.BaseTransport) -> None:
            self.transport = transport

        def datagram_received(self, data: bytes, addr: object) -> None:
            for p in ports:
                self.transport.sendto(data, ("127.0.0.1", p))  # type: ignore[attr-defined]

    loop = asyncio.get_running_loop()
    transport, _ = await loop.create_datagram_endpoint(
        Forward, local_addr=("127.0.0.1", vehicle_port)
    )
    await _until_stdin_closes()
    transport.close()


async def _until_stdin_closes() -> None:
    print("ready", flush=True)
    await asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)


class Grounds:
    """The four ground stations: one thread reads their sockets, stamps what arrives."""

    def __init__(self) -> None:
        self.socks = []
        for _ in range(ENDPOINTS):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
            s.bind(("127.0.0.1", 0))
            self.socks.append(s)
        self.ports = [s.getsockname()[1] for s in self.socks]
        self.latencies_ns: list[int] = []
        self.received = 0
        self.first = self.last = 0.0
        self._stop = False
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while not self._stop:
            ready, _, _ = select.select(self.socks, [], [], 0.1)
            for s in ready:
                data = s.recv(4096)
                now = time.perf_counter_ns()
                if data[0] == 0xFD and data[7] == 111:  # a MAVLink 2 TIMESYNC
                    payload = data[10 : 10 + data[1]].ljust(16, b"\0")  # zeros trimmed
                    self.latencies_ns.append(now - struct.unpack_from("<q", payload, 8)[0])
                    self.received += 1
                    self.first = self.first or now / 1e9
                    self.last = now / 1e9

    def reset(self) -> None:
        self.latencies_ns, self.received, self.first, self.last = [], 0, 0.0, 0.0

    def close(self) -> None:
        self._stop = True
        self._thread.join()
        for s in self.socks:
            s.close()


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _send(sock: socket.socket, mav: mavlink.MAVLink, port: int) -> None:
    msg = mav.timesync_encode(0, time.perf_counter_ns())
    sock.sendto(msg.pack(mav), ("127.0.0.1", port))
    mav.seq = (mav.seq + 1) % 256


def _sustained(grounds: Grounds, heli: socket.socket, mav: mavlink.MAVLink, port: int) -> float:
    """The highest of ``RATES`` (messages/s for one second) delivered to every endpoint at
    ``SUSTAINED`` or better (0 when none was)."""
    best = 0.0
    for rate in RATES:
        time.sleep(0.3)
        grounds.reset()
        t0 = time.monotonic()
        for k in range(rate):
            _send(heli, mav, port)
            if k % 10 == 9:
                time.sleep(max(0.0, (k + 1) / rate - (time.monotonic() - t0)))
        time.sleep(0.3)
        if grounds.received < SUSTAINED * rate * ENDPOINTS:
            break
        best = float(rate)
    return best


def measure(kind: str, seconds: float) -> dict[str, float]:
    grounds = Grounds()
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    vehicle_port = probe.getsockname()[1]
    probe.close()
    child = subprocess.Popen(
        [sys.executable, __file__, "--serve", kind, str(vehicle_port), *map(str, grounds.ports)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert child.stdout is not None and child.stdin is not None
    assert child.stdout.readline().strip() == "ready"
    heli = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    mav = mavlink.MAVLink(None, 1, 1)
    try:
        _send(heli, mav, vehicle_port)  # pins the vehicle link's peer
        time.sleep(0.5)
        grounds.reset()
        cpu0, t0, n = _cpu_s(child.pid), time.monotonic(), 0
        while (elapsed := time.monotonic() - t0) < seconds:
            _send(heli, mav, vehicle_port)
            n += 1
            time.sleep(max(0.0, n / NOMINAL_HZ - (time.monotonic() - t0)))
        cpu = (_cpu_s(child.pid) - cpu0) / elapsed
        lat = sorted(grounds.latencies_ns)
        nominal = {
            "cpu_pct": 100 * cpu,
            "median_us": statistics.median(lat) / 1e3,
            "p99_us": lat[int(0.99 * (len(lat) - 1))] / 1e3,
            "delivered_nominal": grounds.received / (n * ENDPOINTS),
        }
        nominal["sustained_msg_s"] = _sustained(grounds, heli, mav, vehicle_port)
        return nominal
    finally:
        child.stdin.close()
        child.wait(10)
        heli.close()
        grounds.close()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--serve", nargs="+", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.serve:
        kind, vehicle, *ports = args.serve
        serve = serve_deckhand if kind == "deckhand" else serve_bare
        asyncio.run(serve(int(vehicle), [int(x) for x in ports]))
        return
    rows = {kind: measure(kind, args.seconds) for kind in ("deckhand", "bare")}
    for kind, r in rows.items():
        print(
            f"{kind:9s} at {NOMINAL_HZ:.0f} msg/s to {ENDPOINTS} endpoints: "
            f"CPU {r['cpu_pct']:.1f}% of a core, hop latency median {r['median_us']:.0f} us, "
            f"p99 {r['p99_us']:.0f} us, delivered {100 * r['delivered_nominal']:.1f}%; "
            f"sustained {r['sustained_msg_s']:.0f} msg/s to all {ENDPOINTS}"
        )
    d, b = rows["deckhand"], rows["bare"]
    ratio = d["sustained_msg_s"] / b["sustained_msg_s"] if b["sustained_msg_s"] else 0.0
    print(
        f"deckhand / bare: sustained throughput {ratio:.2f}, latency added per hop "
        f"{(d['median_us'] - b['median_us']):.0f} us (median), CPU at nominal "
        f"{d['cpu_pct']:.1f}% of a core (target under 5%)"
    )


if __name__ == "__main__":
    main()
