"""Recording costs: import throughput against a raw append, and the daemon's CPU use.

    python benchmarks/ingest.py [--messages N] [--seconds S] [--skip-daemon]

1. Import: N TARGETS frames (as a capture) through ``import_capture`` into a fresh SQLite file
   (and a fresh PostgreSQL schema when DECKHAND_TEST_PG_URL is set), in messages per second,
   against the physical floor of recording: appending the same bytes to a file, one
   message's bytes per write, fsynced at the end. Target: at least 50,000 TARGETS/s into
   SQLite.
2. The daemon: ``deckhand log`` in a subprocess recording two platform links at 20 Hz and a
   helicopter at 50 messages/s over UDP for S seconds of wall time; its CPU time (user +
   system, from /proc) as a share of one core. Target: under 3%.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.storage.db import open_database
from gcs.storage.ingest import import_capture
from protocol import Targets, encode

LAT0, LON0 = 32.0355716666667, 118.814568333333


def targets(k: int) -> Targets:
    lat = LAT0 + (k % 5000) * 1e-7
    pts = tuple((lat + i * 1.1e-5, LON0 - i * 2.3e-6) for i in range(8))
    return Targets(pts, 1.5, -0.25, ((k * 0.37) % 360.0) - 180.0, k % 256)


def capture(n: int) -> tuple[bytes, int]:
    frames = [encode(targets(k), k % 256) for k in range(1000)]
    return b"".join(frames[k % 1000] for k in range(n)), len(frames[0])


def raw_append_rate(data: bytes, frame: int, path: Path) -> float:
    n = len(data) // frame
    start = time.perf_counter()
    with path.open("ab") as f:
        for off in range(0, len(data), frame):
            f.write(data[off : off + frame])
        f.flush()
        os.fsync(f.fileno())
    return n / (time.perf_counter() - start)


def import_rate(url: str, data: bytes, n: int) -> tuple[float, float]:
    """(messages per second of wall time, per second of this process's CPU time)."""
    engine = open_database(url)
    start, cpu = time.perf_counter(), time.process_time()
    result = import_capture(engine, data, source_name="benchmark", started_at_s=time.time())
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    engine.dispose()
    assert result.rows["targets"] == n
    return n / elapsed, n / cpu


def pg_schema_url(base: str) -> tuple[str, str]:
    from sqlalchemy import create_engine, text

    schema = f"bench_{uuid.uuid4().hex[:10]}"
    admin = create_engine(base)
    with admin.begin() as conn:
        conn.execute(text(f"CREATE SCHEMA {schema}"))
    admin.dispose()
    sep = "&" if "?" in base else "?"
    return f"{base}{sep}options=-csearch_path%3D{schema}", schema


def drop_schema(base: str, schema: str) -> None:
    from sqlalchemy import create_engine, text

    admin = create_engine(base)
    with admin.begin() as conn:
        conn.execute(text(f"DROP SCHEMA {schema} CASCADE"))
    admin.dispose()


def bench_import(n: int, tmp: Path) -> None:
    data, frame = capture(n)
    floor = raw_append_rate(data, frame, tmp / "raw.bin")
    sqlite_rate, sqlite_cpu = import_rate(str(tmp / "ingest.sqlite"), data, n)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"raw append to a file:  {floor:12,.0f} messages/s (the floor of recording)")
    verdict = "meets" if sqlite_rate >= 50_000 else "MISSES"
    print(
        f"import into SQLite:    {sqlite_rate:12,.0f} TARGETS/s "
        f"({sqlite_rate / floor:.3f} of the raw append; {verdict} the 50,000/s target); "
        f"{sqlite_cpu:,.0f} per CPU-second"
    )
    base = os.environ.get("DECKHAND_TEST_PG_URL")
    if not base:
        print("import into PostgreSQL: skipped (DECKHAND_TEST_PG_URL not set)")
        return
    url, schema = pg_schema_url(base)
    try:
        pg_rate, pg_cpu = import_rate(url, data, n)
    finally:
        drop_schema(base, schema)
    print(
        f"import into PostgreSQL:{pg_rate:12,.0f} TARGETS/s ({pg_rate / floor:.3f} of raw); "
        f"{pg_cpu:,.0f} per CPU-second of deckhand (the server's not counted)"
    )


class Feeder(threading.Thread):
    """Two platforms at 20 Hz and a helicopter at 50 Hz, over UDP, on a fixed schedule."""

    def __init__(self, ports: tuple[int, int, int]) -> None:
        super().__init__(daemon=True)
        self.ports = ports
        self.stop = threading.Event()
        self.sent = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)

    def _mav(self, k: int) -> bytes:
        m = self.mav
        if k % 2:
            msg = m.global_position_int_encode(
                20 * k, 320355716, 1188145683, 25000, 5000, 1, 2, 3, 9000
            )
        else:
            msg = m.attitude_encode(20 * k, 0.01, -0.02, 0.7, 0.1, 0.2, 0.3)
        return bytes(msg.pack(m))

    def run(self) -> None:
        p1, p2, heli = self.ports
        k, t = 0, time.monotonic()
        while not self.stop.is_set():  # 100 Hz ticks
            if k % 5 == 0:
                frame = encode(targets(k), (k // 5) % 256)
                self.sock.sendto(frame, ("127.0.0.1", p1))
                self.sock.sendto(frame, ("127.0.0.1", p2))
                self.sent += 2
            if k % 2 == 0:
                self.sock.sendto(self._mav(k), ("127.0.0.1", heli))
                self.sent += 1
            k += 1
            t += 0.01
            time.sleep(max(0.0, t - time.monotonic()))


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


PEER = """
import asyncio, sys
class Count(asyncio.DatagramProtocol):
    def datagram_received(self, data, addr): pass
async def main():
    loop = asyncio.get_running_loop()
    for port in sys.argv[1:]:
        await loop.create_datagram_endpoint(Count, local_addr=("127.0.0.1", int(port)))
    print("started session", file=sys.stderr, flush=True)
    await asyncio.sleep(3600)
asyncio.run(main())
"""


def cpu_share(cmd: list[str], ports: tuple[int, int, int], seconds: float) -> tuple[float, float]:
    """(% of one core, messages/s fed) of a receiver process over ``seconds`` of wall time."""
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    while "started session" not in proc.stderr.readline():
        assert proc.poll() is None, f"{cmd[:4]} did not start"
    feeder = Feeder(ports)
    feeder.start()
    time.sleep(2.0)  # warm-up: links up, first commits done
    cpu0, wall0, sent0 = cpu_s(proc.pid), time.monotonic(), feeder.sent
    time.sleep(seconds)
    cpu1, wall1, sent1 = cpu_s(proc.pid), time.monotonic(), feeder.sent
    feeder.stop.set()
    proc.terminate()
    proc.communicate(timeout=30)
    return 100.0 * (cpu1 - cpu0) / (wall1 - wall0), (sent1 - sent0) / (wall1 - wall0)


def bench_daemon(seconds: float, tmp: Path) -> None:
    ports = (free_port(), free_port(), free_port())
    cmd = [
        sys.executable, "-m", "gcs.cli", "log",
        "--platform", f"udp:127.0.0.1:{ports[0]}", "--platform", f"udp:127.0.0.1:{ports[1]}",
        "--vehicle", f"udp:127.0.0.1:{ports[2]}", "--db", str(tmp / "daemon.sqlite"),
    ]  # fmt: skip
    share, rate = cpu_share(cmd, ports, seconds)
    peer, _ = cpu_share([sys.executable, "-c", PEER, *map(str, ports)], ports, seconds)
    verdict = "meets" if share < 3.0 else "MISSES"
    print(
        f"daemon recording 2 x 20 Hz platform + 50 Hz MAVLink ({rate:.0f} messages/s) for "
        f"{seconds:.0f} s: {share:.2f}% of one core ({verdict} the 3% target)"
    )
    print(
        f"peer: a bare asyncio receiver on the same three sockets, doing nothing: {peer:.2f}% "
        f"(the daemon costs {share / peer:.1f}x the bare receiving)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=200_000)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--skip-daemon", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bench_import(args.messages, Path(tmp))
        if not args.skip_daemon:
            bench_daemon(args.seconds, Path(tmp))


if __name__ == "__main__":
    main()
