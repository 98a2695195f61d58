"""ArduPilot FOLLOW on the simulated helicopter follows the platform's MAVLink beacon with
nothing else from deckhand (virtual clock).

deckhand runs only the station, the router and the beacon to the vehicle link
(``--beacon-to-vehicle``: no pilot, no mission, no endpoint), fed by the simulated platform
driving its line course (30 m back and forth, U-turns of 6 m radius). The test is the ground
station: a pymavlink client on a second link of the helicopter's sets FOLL_ENABLE 1,
FOLL_SYSID 17 and a follow offset of 10 m up (FOLL_OFS_Z -10, NED; FOLL_ALT_TYPE stays
ArduPilot's default, 1: the beacon's relative_alt), takes off in GUIDED and switches to
FOLLOW. The helicopter's true position is then compared with the platform's true antenna.
"""

from __future__ import annotations

import asyncio
import itertools
import math
import socket
from typing import Any

from beacon_rig import BeaconRig, until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge import clock
from protocol.geodesy import flat_earth_offset
from sim_vehicle.heli.runner import HeliRunner
from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
SPEED_M_S = 2.0
ABOVE_M = 10.0
FOLLOW_MODE = 23  # ArduCopter FOLLOW
SETTLE_S = 30.0  # of FOLLOW before the error is measured
MEASURE_S = 60.0  # two laps of the line course


class GroundStation:
    """The test's pymavlink client on its own link to the helicopter."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.mav = M.MAVLink(None, 255, 190)
        self.reader = M.MAVLink(None)
        self.reader.robust_parsing = True
        self.heli: tuple[str, int] | None = None
        self.acks: list[Any] = []
        self.texts: list[str] = []

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.sock.getsockname()[1]}"

    async def listen(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            data, self.heli = await loop.sock_recvfrom(self.sock, 4096)
            for m in self.reader.parse_buffer(data) or []:
                if m.get_type() == "COMMAND_ACK":
                    self.acks.append(m)
                elif m.get_type() == "STATUSTEXT":
                    self.texts.append(m.text)

    async def beat(self) -> None:
        while True:
            if self.heli is not None:
                self.send(self.mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID,
                                                    0, 0, M.MAV_STATE_ACTIVE))  # fmt: skip
            await asyncio.sleep(1.0)

    def send(self, msg: Any) -> None:
        assert self.heli is not None
        self.sock.sendto(msg.pack(self.mav), self.heli)

    async def command(self, cmd: int, *p: float, tries: int = 60) -> None:
        """COMMAND_LONG until accepted, once a second (arming waits for the pre-arm checks)."""
        args = [*p, *[0.0] * (7 - len(p))]
        for _ in range(tries):
            self.acks.clear()
            self.send(self.mav.command_long_encode(1, 1, cmd, 0, *args))
            await until(lambda: any(a.command == cmd for a in self.acks), 5.0)
            if any(a.command == cmd and a.result == M.MAV_RESULT_ACCEPTED for a in self.acks):
                return
            await asyncio.sleep(1.0)
        raise AssertionError(f"command {cmd} refused: {self.texts[-5:]}")

    def set_param(self, name: str, value: float) -> None:
        self.send(self.mav.param_set_encode(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32))


def test_ardupilot_follow_follows_the_platform_beacon_alone() -> None:
    errors: list[tuple[float, float]] = []  # (horizontal, vertical) m, every 0.1 s
    seen: dict[str, Any] = {}
    track: list[tuple[float, float]] = []  # the antenna while measured

    async def main() -> None:
        async with BeaconRig(SPEED_M_S) as rig:
            sim = rig.sim
            lat, lon = sim.latlon(*sim.takeoff_ne_m)
            home = (lat, lon, sim.geometry.ground_alt_m)
            vehicle = SimVehicle("ardupilot", home)
            vehicle.boot_s = asyncio.get_running_loop().time()
            heli = HeliRunner(vehicle)
            gcs = GroundStation()
            await heli.open([f"udpout:127.0.0.1:{rig.port('vehicle')}", gcs.url])
            tasks = [asyncio.create_task(c) for c in (heli.run(), gcs.listen(), gcs.beat())]
            try:
                await fly(gcs, vehicle)
                seen["start_m"] = _error(vehicle, home, sim)[0]
                await asyncio.sleep(SETTLE_S)
                for _ in range(round(MEASURE_S / 0.1)):
                    errors.append(_error(vehicle, home, sim))
                    track.append(_antenna_ne(home, sim))
                    await asyncio.sleep(0.1)
                seen["mode"] = vehicle.flight.behaviour
                seen["params"] = {k: vehicle.params[k] for k in ("FOLL_SYSID", "FOLL_OFS_Z")}
                assert rig.runtime.router is not None
                counts = rig.runtime.router.counts
                seen["beacon_sent"] = counts["beacon", "to_vehicle"]
                seen["to_vehicle"] = {k[0] for k, n in counts.items() if "vehicle" in k[1] and n}
                seen["pilot"] = rig.runtime.pilot
            finally:
                for t in tasks:
                    t.cancel()
                await asyncio.gather(*tasks, return_exceptions=True)
                await heli.close()
                gcs.sock.close()

    clock.run(main(), speedup=None)
    horizontal = [h for h, _ in errors]
    vertical = [v for _, v in errors]
    rms = math.sqrt(sum(h * h for h in horizontal) / len(horizontal))
    path_m = sum(math.dist(a, b) for a, b in itertools.pairwise(track))
    print(
        f"\nFOLLOW on the platform beacon at {SPEED_M_S} m/s from {seen['start_m']:.1f} m "
        f"away: horizontal error rms {rms:.2f} m, "
        f"max {max(horizontal):.2f} m; height error max {max(map(abs, vertical)):.2f} m "
        f"({len(errors)} samples over {MEASURE_S:.0f} s after {SETTLE_S:.0f} s of FOLLOW)"
    )
    assert seen["mode"] == "follow" and seen["pilot"] is None
    assert seen["start_m"] > 3.0  # FOLLOW began away from the platform
    assert path_m > 0.9 * SPEED_M_S * MEASURE_S  # while the platform drove
    assert seen["params"] == {"FOLL_SYSID": 17.0, "FOLL_OFS_Z": -ABOVE_M}
    assert seen["beacon_sent"] > 20 * (SETTLE_S + MEASURE_S)  # the TARGETS rate throughout
    assert seen["to_vehicle"] == {"beacon"}  # deckhand sent the helicopter nothing else
    assert rms < 1.0 and max(horizontal) < 2.0, (rms, max(horizontal))
    assert max(map(abs, vertical)) < 0.5


async def fly(gcs: GroundStation, vehicle: SimVehicle) -> None:
    """Set FOLLOW up, take off in GUIDED to the follow height, then FOLLOW."""
    await until(lambda: gcs.heli is not None)
    for name, value in (("FOLL_ENABLE", 1.0), ("FOLL_SYSID", 17.0), ("FOLL_OFS_Z", -ABOVE_M)):
        gcs.set_param(name, value)
    await until(lambda: vehicle.params["FOLL_OFS_Z"] == -ABOVE_M, 5.0)
    await gcs.command(M.MAV_CMD_DO_SET_MODE, 1, 4)  # GUIDED
    await gcs.command(M.MAV_CMD_DO_AUX_FUNCTION, 32, 0)  # the heli's interlock low to arm
    await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    await gcs.command(M.MAV_CMD_DO_AUX_FUNCTION, 32, 2)  # motor interlock on: rotor run-up
    await gcs.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, ABOVE_M)
    await until(lambda: vehicle.flight.dyn.u > ABOVE_M - 0.5, 120.0)
    await gcs.command(M.MAV_CMD_DO_SET_MODE, 1, FOLLOW_MODE)


def _error(vehicle: SimVehicle, home: tuple[float, float, float], sim: Any) -> tuple[float, float]:
    """The helicopter from the platform's true antenna: (horizontal m, height error m).

    The ground is flat, so the beacon's relative_alt (the antenna above its first fix) is 0 and
    FOLLOW's height is FOLL_OFS_Z's 10 m above the helicopter's home."""
    n, e = _antenna_ne(home, sim)
    d = vehicle.flight.dyn
    return math.hypot(d.n - n, d.e - e), d.u - ABOVE_M


def _antenna_ne(home: tuple[float, float, float], sim: Any) -> tuple[float, float]:
    antenna = sim.latlon(*sim.car.body_point(*sim.geometry.antenna))
    return flat_earth_offset(home[0], home[1], antenna[0], antenna[1])
