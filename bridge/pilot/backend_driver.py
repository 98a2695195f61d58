"""The pilot's side of a ``VehicleBackend`` (MAVSDK): commands out, mission events back.

``BackendDriver(backend, apply, now)`` takes the mission's commands with ``submit`` (never
blocking the mission's step) and carries them out on two lanes, so that a command waiting for
its acknowledgement never holds up the 20 Hz set-points: commands in order, set-points
latest-first. Every backend event becomes the mission's events through
``bridge.backends.mission_events.MissionEvents``; the backend reports armed and mode only when
they change, so each position (at most once a second) also counts as the vehicle's heartbeat.
A loss of offboard is handed to ``on_lost`` (the pilot pauses the mission and raises an alarm).
With ``on_fault`` (the pilot's supervisor) a command the backend raises on, or an event that
cannot be converted, is handed to it and the lanes go on; without, it ends ``run``.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable

from bridge.backends.base import BackendEvent, OffboardLost, PositionEvent, VehicleBackend
from bridge.backends.mission_events import MissionEvents
from bridge.mission.commands import Command, Record, SendSetPoint
from bridge.mission.events import Event, VehicleHeartbeat

Apply = Callable[[list[Event], float], None]
OnFault = Callable[[str, BaseException], None]
HEARD_PERIOD_S = 1.0
QUEUE_SIZE = 256


class BackendDriver:
    """Runs one backend for the pilot; ``run()`` until cancelled."""

    def __init__(
        self,
        backend: VehicleBackend,
        apply: Apply,
        now: Callable[[], float],
        on_lost: Callable[[OffboardLost], None] | None = None,
        on_fault: OnFault | None = None,
    ) -> None:
        self.backend = backend
        self.apply = apply
        self.now = now
        self.on_lost = on_lost
        self.on_fault = on_fault
        self.convert = MissionEvents()
        self.sent: dict[str, int] = {}
        self.dropped = 0
        self._commands: asyncio.Queue[Command] = asyncio.Queue(QUEUE_SIZE)
        self._setpoint: SendSetPoint | None = None
        self._setpoint_ready = asyncio.Event()
        self._heard_s = float("-inf")

    def submit(self, cmd: Command) -> None:
        """Queue one command (a newer set-point replaces one not yet sent)."""
        if isinstance(cmd, Record):
            return
        if isinstance(cmd, SendSetPoint):
            self._setpoint = cmd
            self._setpoint_ready.set()
            return
        if self._commands.full():
            self._commands.get_nowait()
            self.dropped += 1
        self._commands.put_nowait(cmd)

    async def run(self) -> None:
        tasks = [
            asyncio.ensure_future(self._carry_commands()),
            asyncio.ensure_future(self._carry_setpoints()),
            asyncio.ensure_future(self._consume()),
        ]
        try:
            done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in done:
                task.result()
        finally:
            for task in tasks:
                task.cancel()
            for task in tasks:
                with contextlib.suppress(asyncio.CancelledError):
                    await task

    async def _carry_commands(self) -> None:
        while True:
            await self._execute(await self._commands.get())

    async def _carry_setpoints(self) -> None:
        while True:
            await self._setpoint_ready.wait()
            self._setpoint_ready.clear()
            cmd, self._setpoint = self._setpoint, None
            if cmd is not None:
                await self._execute(cmd)

    async def _execute(self, cmd: Command) -> None:
        name = type(cmd).__name__
        try:
            await self.backend.execute(cmd)
        except Exception as exc:
            if self.on_fault is None:
                raise
            self.on_fault(f"backend {name}", exc)
            return
        self._count(name)

    def _count(self, name: str) -> None:
        self.sent[name] = self.sent.get(name, 0) + 1

    async def _consume(self) -> None:
        async for event in self.backend.events():
            try:
                self._handle(event)
            except Exception as exc:
                if self.on_fault is None:
                    raise
                self.on_fault("backend event", exc)

    def _handle(self, event: BackendEvent) -> None:
        now = self.now()
        events = self.convert.convert(event)
        if isinstance(event, PositionEvent) and now - self._heard_s >= HEARD_PERIOD_S:
            self._heard_s = now
            events.append(VehicleHeartbeat(self.convert.armed, self.convert.mode))
        if events:
            self.apply(events, now)
        if isinstance(event, OffboardLost) and self.on_lost is not None:
            self.on_lost(event)
