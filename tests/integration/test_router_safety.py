"""The router's safety rule on the flying demo (virtual clock), pymavlink clients as the other
ground stations on real loopback sockets.

While the mission flies, a plain endpoint's mode change and set-point are refused and counted
(the helicopter keeps flying the mission); before the mission starts the same commands pass.
A ``control=1`` endpoint's GUIDED is no take-over; its LAND is: the helicopter lands and the
mission holds, naming the endpoint.
"""

from __future__ import annotations

import asyncio
import socket
from typing import Any

from demo_helpers import phase_is, run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

M = mavlink


class Client:
    """A ground station on a UDP socket: answers go back to where the router sent from."""

    def __init__(self, system: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.mav = M.MAVLink(None, system, 190)
        self.to: Any = None
        self.acks: list[Any] = []

    async def pump(self) -> None:
        loop = asyncio.get_running_loop()
        reader = M.MAVLink(None)
        reader.robust_parsing = True
        while True:
            data, self.to = await loop.sock_recvfrom(self.sock, 4096)
            msgs = reader.parse_buffer(data) or []
            self.acks += [m for m in msgs if m.get_type() == "COMMAND_ACK"]

    def send(self, msg: Any) -> None:
        self.sock.sendto(msg.pack(self.mav), self.to)

    def mode(self, number: int) -> None:
        self.send(self.mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, number, 0, 0,
                                               0, 0, 0))  # fmt: skip


def test_plain_endpoints_are_refused_while_the_mission_flies_and_control_takes_over() -> None:
    plain, safety = Client(250), Client(251)
    records: list[Record] = []

    async def script(ctx: DemoContext) -> None:
        system = ctx.system
        stats = system.station.stats
        pumps = [asyncio.create_task(c.pump()) for c in (plain, safety)]
        await wait_for(ctx, lambda: plain.to is not None and safety.to is not None)
        plain.mode(4)  # GUIDED before the mission: it passes and the helicopter answers
        await wait_for(ctx, lambda: bool(plain.acks))
        assert plain.acks[0].target_system == 250  # routed back to the one who asked
        system.pilot.start()
        await wait_for(ctx, phase_is(ctx, "transit", "align", "descend"))
        plain.mode(6)  # RTL while flying: refused
        plain.send(plain.mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0,
                                                                  0, 0, 0, 0, 0))  # fmt: skip
        await wait_for(ctx, lambda: stats()["plain"].refused == 2)
        assert system.vehicle.flight.behaviour == "guided"
        safety.mode(4)  # GUIDED: the mission's own mode, no take-over
        await wait_for(ctx, lambda: len(safety.acks) == 1)
        assert not any(r.name == "taken over" for r in records)
        safety.mode(9)  # LAND: the safety pilot takes over
        await wait_for(ctx, lambda: system.vehicle.flight.behaviour == "land")
        await wait_for(ctx, phase_is(ctx, "hold"))
        for p in pumps:
            p.cancel()

    options = DemoOptions(out=(
        f"udpout:127.0.0.1:{plain.port}?name=plain",
        f"udpout:127.0.0.1:{safety.port}?control=1&name=safety",
    ))  # fmt: skip
    hold = DemoRun(script=script, autostart=False,
                   until=lambda ctx: ctx.system.pilot.mission.phase.value == "hold")  # fmt: skip
    report = run_virtual(options, hold, records)
    assert report["ended"] == "until", report
    refused = [r.detail for r in records if r.name == "endpoint refused"]
    assert refused == ["plain: COMMAND_LONG DO_SET_MODE dropped (the mission flies)"]
    taken = [r.detail for r in records if r.name == "taken over"]
    assert taken == ["by endpoint safety: COMMAND_LONG DO_SET_MODE: mode LAND"]
