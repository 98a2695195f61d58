"""``deckhand sim heli --deck-from URL``: the helicopter's deck from the platform's own frames.

First the deck against the simulated platform's truth (its radio on the virtual clock, a
turning course): the points it gives, moved on from the newest frame, must be where the true
points are. Then the two simulators as their own processes: a DO_GRIPPER from a ground station
is judged against the deck (a grab far from the buckets fails, naming the distance), where
before every one was refused with "Gripper: no deck to work on".
"""

from __future__ import annotations

import asyncio
import math
import socket
import subprocess
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge import clock
from protocol.geodesy import local_offset
from sim_vehicle.heli.targets_deck import TargetsDeck
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.radio import RadioConfig

pytestmark = pytest.mark.timeout(120)


def _errors(role: str) -> tuple[list[float], list[float], float]:
    """Sorted point errors (m), velocity errors (m/s) and the worst deck height error (m),
    sampled over a minute on the circle course (a steady turn)."""
    pos: list[float] = []
    vel: list[float] = []
    alt = [0.0]

    async def main() -> None:
        loop = asyncio.get_running_loop()
        cfg = PlatformConfig()
        deck = TargetsDeck(loop.time, cfg.geometry.ground_alt_m)
        port = Port(role, lambda data: deck.on_data(data, loop.time()), RadioConfig(baud=57_600))
        runner = PlatformRunner([port], cfg, build_course("circle"))
        task = loop.create_task(runner.run(60.0))
        for _ in range(300):
            await asyncio.sleep(0.173)
            sim, got = runner.sim, deck.point_positions()
            if not got:
                continue
            truth = zip(sim.point_positions(), sim.point_velocities(), strict=True)
            mine = zip(got, deck.point_velocities(), strict=True)
            for ((tl, tn), tv), ((gl, gn), gv) in zip(truth, mine, strict=True):
                pos.append(math.hypot(*local_offset(tl, tn, gl, gn)))
                vel.append(math.hypot(tv[0] - gv[0], tv[1] - gv[1]))
            alt[0] = max(alt[0], abs(deck.deck_alt_m - sim.deck_alt_m))
        await task

    clock.run(main(), speedup=None)
    return sorted(pos), sorted(vel), alt[0]


def _p95(values: list[float]) -> float:
    return values[int(len(values) * 0.95)]


@pytest.mark.parametrize("role", ["heli", "gs"])
def test_the_deck_from_frames_is_where_the_true_points_are(role: str) -> None:
    pos, vel, alt = _errors(role)
    assert len(pos) > 1000
    assert _p95(pos) < 0.06 and pos[-1] < 0.1, (_p95(pos), pos[-1])  # RTK noise, the frame's age
    assert _p95(vel) < 0.15, _p95(vel)  # the turn's share (6 m arms) included
    assert alt < 0.05, alt  # from STATUS (gs) or the take-off height (heli: TARGETS only)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _gripper_answer(gcs: socket.socket, timeout_s: float = 30.0) -> str:
    """Send DO_GRIPPER grab to whoever sends heartbeats to ``gcs`` until a gripper text other
    than "no platform frames heard" (the platform's first frames take a moment)."""
    mav = mavlink.MAVLink(None, 255, 190)
    mav.robust_parsing = True
    gcs.settimeout(0.5)
    deadline, peer, sent = time.monotonic() + timeout_s, None, 0.0
    while time.monotonic() < deadline:
        if peer is not None and time.monotonic() - sent > 2.0:
            cmd = mav.command_long_encode(1, 1, mavlink.MAV_CMD_DO_GRIPPER, 0, 1,
                                          mavlink.GRIPPER_ACTION_GRAB, 0, 0, 0, 0, 0)  # fmt: skip
            gcs.sendto(cmd.pack(mav), peer)
            sent = time.monotonic()
        try:
            data, peer = gcs.recvfrom(65536)
        except TimeoutError:
            continue
        for msg in mav.parse_buffer(data) or []:
            text = str(msg.text) if msg.get_type() == "STATUSTEXT" else ""
            if text.startswith("Gripper") and "no platform frames" not in text:
                return text
    raise AssertionError("no gripper answer")


def test_sim_heli_judges_its_gripper_against_the_platforms_frames(
    python_exe: str, procs: list[subprocess.Popen[str]]
) -> None:
    deck_port, gcs_port = _free_port(), _free_port()
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", gcs_port))
    cli = [python_exe, "-m", "gcs.cli", "sim"]
    procs.append(subprocess.Popen(
        [*cli, "heli", "--mavlink", f"udpout:127.0.0.1:{gcs_port}",
         "--deck-from", f"udp:127.0.0.1:{deck_port}"],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip
    time.sleep(0.5)  # the helicopter binds its deck port first
    procs.append(subprocess.Popen(
        [*cli, "platform", "--out", f"udpout:127.0.0.1:{deck_port}"],
        stderr=subprocess.DEVNULL, text=True,
    ))  # fmt: skip
    text = _gripper_answer(gcs)
    gcs.close()
    assert "no deck" not in text, text
    assert text.startswith("Gripper: grab failed,") and " m from bucket " in text, text
