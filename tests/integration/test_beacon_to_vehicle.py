"""The platform's beacon on the vehicle link (``--beacon-to-vehicle``): a pymavlink client in
the helicopter's place, on a real loopback link, hears system 17 as a GROUND_ROVER whose
GLOBAL_POSITION_INT moves at the platform's speed at the TARGETS rate (virtual clock)."""

from __future__ import annotations

import asyncio
import itertools
import socket
from typing import Any

from beacon_rig import BeaconRig, until
from demo_helpers import gpi_apart_m, gpi_speed_m_s
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge import clock

M = mavlink
SPEED_M_S = 3.0


def test_a_client_in_the_vehicles_place_hears_the_platform_moving() -> None:
    got: list[tuple[float, Any]] = []  # (loop time, message) from system 17
    others: list[str] = []  # what else came down the vehicle link
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    heli = M.MAVLink(None, 1, 1)

    async def vehicle(to: tuple[str, int]) -> None:
        """A helicopter's side: a HEARTBEAT a second (the link learns its peer), and listening."""
        loop = asyncio.get_running_loop()
        reader = M.MAVLink(None)
        reader.robust_parsing = True

        async def beat() -> None:
            while True:
                hb = heli.heartbeat_encode(M.MAV_TYPE_HELICOPTER, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                           0, 0, M.MAV_STATE_STANDBY)  # fmt: skip
                await loop.sock_sendto(sock, hb.pack(heli), to)
                await asyncio.sleep(1.0)

        beating = asyncio.create_task(beat())
        try:
            while True:
                data = await loop.sock_recv(sock, 4096)
                for m in reader.parse_buffer(data) or []:
                    if m.get_type() == "BAD_DATA":
                        continue
                    if m.get_srcSystem() == 17:
                        got.append((loop.time(), m))
                    else:
                        others.append(m.get_type())
        finally:
            beating.cancel()

    def positions() -> list[tuple[float, Any]]:
        return [(t, m) for t, m in got if m.get_type() == "GLOBAL_POSITION_INT"]

    counts: dict[tuple[str, str], int] = {}
    t0: list[float] = []

    async def main() -> None:
        async with BeaconRig(SPEED_M_S) as rig:
            assert rig.runtime.router is not None and not rig.runtime.router.endpoints
            task = asyncio.create_task(vehicle(("127.0.0.1", rig.port("vehicle"))))
            await until(lambda: bool(positions()) and gpi_speed_m_s(positions()[-1][1]) > 2.95)
            t0.append(positions()[-1][0])  # the platform at its speed (it starts from rest)
            await until(lambda: positions()[-1][0] - t0[0] >= 10.0)
            task.cancel()
            counts.update(rig.runtime.router.counts)

    clock.run(main(), speedup=None)
    sock.close()
    beats = [m for _, m in got if m.get_type() == "HEARTBEAT"]
    assert beats and all(b.type == M.MAV_TYPE_GROUND_ROVER for b in beats)
    pos = [(t, m) for t, m in positions() if t >= t0[0]]
    path_m = sum(gpi_apart_m(a, b) for (_, a), (_, b) in itertools.pairwise(pos))
    elapsed_s = (pos[-1][1].time_boot_ms - pos[0][1].time_boot_ms) / 1000
    speed = path_m / elapsed_s
    rate = (len(pos) - 1) / (pos[-1][0] - pos[0][0])
    print(f"\nbeacon on the vehicle link: {speed:.3f} m/s over {elapsed_s:.1f} s, {rate:.1f} Hz")
    assert abs(speed - SPEED_M_S) < 0.15, speed  # the path, at the platform's speed
    assert abs(gpi_speed_m_s(pos[-1][1]) - SPEED_M_S) < 0.15
    assert 18.0 < rate < 21.0, rate  # the TARGETS rate, 20 Hz
    assert not others  # deckhand sends the vehicle nothing but the beacon here
    assert counts["beacon", "to_vehicle"] >= len(got)
    # the named values and plans stay with the endpoints: only the beacon's two kinds came
    assert {m.get_type() for _, m in got} == {"HEARTBEAT", "GLOBAL_POSITION_INT"}
