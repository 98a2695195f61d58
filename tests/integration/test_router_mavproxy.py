"""Real MAVProxy as the other ground stations, on ``--out`` endpoints of the flying demo.

Two MAVProxy processes (headless: ``--master`` on the endpoint, commands on a pipe) watch the
demo fly: the safety pilot's on a ``control=1`` endpoint, a watcher's on a ``readonly=1``
one. Both see the helicopter (its HEARTBEAT, GLOBAL_POSITION_INT, its parameters) and the
platform as a second system (17, ``bridge.router.beacon``); the
watcher's ``mode RTL`` is dropped and counted, the safety pilot's reaches the simulated
helicopter, which flies RTL, and the mission holds, naming the endpoint.
"""

from __future__ import annotations

import asyncio
import shutil
import subprocess
import threading
from pathlib import Path

import pytest
from demo_helpers import phase_is, wait_for

from bridge import clock
from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun, run_demo
from gcs.demo.system import DemoOptions, free_udp_port

pytestmark = pytest.mark.skipif(shutil.which("mavproxy.py") is None, reason="no mavproxy.py")
SPEEDUP = 4.0


class MavProxy:
    """``mavproxy.py --master=udp:127.0.0.1:PORT``, fed commands, its output collected."""

    def __init__(self, port: int, where: Path) -> None:
        where.mkdir()
        self.proc = subprocess.Popen(
            ["mavproxy.py", f"--master=udp:127.0.0.1:{port}", "--no-state", "--nowait"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            cwd=where, text=True, bufsize=1,
        )  # fmt: skip
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)

    def say(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def has(self, text: str) -> bool:
        return any(text in line for line in list(self.lines))

    async def heard(self, text: str) -> None:
        """Await ``text`` in MAVProxy's output (its own reader thread collects it)."""
        while not self.has(text):
            if self.proc.poll() is not None:
                raise AssertionError(f"MAVProxy ended: {''.join(self.lines)[-2000:]}")
            await asyncio.sleep(0.1)

    def close(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def test_mavproxy_watches_and_the_safety_pilot_takes_over(tmp_path: Path) -> None:
    safety_port, watch_port = free_udp_port(), free_udp_port()
    safety = MavProxy(safety_port, tmp_path / "safety")
    watch = MavProxy(watch_port, tmp_path / "watch")
    records: list[Record] = []
    done = False

    async def script(ctx: DemoContext) -> None:
        nonlocal done
        system = ctx.system
        system.pilot.add_listener(records.append)
        for mp in (safety, watch):
            await mp.heard("online system 1")
        await safety.heard("Received ")  # "Received 68 parameters": through the router
        await safety.heard("Detected vehicle 17:1")  # the platform's beacon, a second system
        await wait_for(ctx, phase_is(ctx, "transit", "align", "descend", "grab", "climb"))
        for mp in (safety, watch):
            mp.say("status GLOBAL_POSITION_INT")
            await mp.heard("GLOBAL_POSITION_INT {")
        refused = system.station.stats()["watch"].refused
        watch.say("mode RTL")
        await wait_for(ctx, lambda: any(r.name == "endpoint refused" for r in records))
        assert system.station.stats()["watch"].refused > refused
        assert system.vehicle.flight.behaviour != "rtl"
        safety.say("mode RTL")
        await wait_for(ctx, lambda: system.vehicle.flight.behaviour == "rtl")
        await wait_for(ctx, phase_is(ctx, "hold"))
        done = True

    run = DemoRun(script=script, until=lambda _ctx: done, duration_s=400)
    try:
        report = clock.run(
            run_demo(DemoOptions(out=(
                f"udpout:127.0.0.1:{safety_port}?control=1&name=safety",
                f"udpout:127.0.0.1:{watch_port}?readonly=1&name=watch",
            )), run),
            speedup=SPEEDUP, elastic=True,
        )  # fmt: skip
    finally:
        safety.close()
        watch.close()
    assert report["ended"] == "until", report
    taken = [r for r in records if r.name == "taken over"]
    assert taken and "by endpoint safety" in taken[0].detail and "RTL" in taken[0].detail
    refused = [r for r in records if r.name == "endpoint refused"]
    assert refused[0].detail.startswith("watch: COMMAND_LONG DO_SET_MODE dropped (read-only")
