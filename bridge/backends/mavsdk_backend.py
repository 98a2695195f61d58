"""The MAVSDK backend (the ``mavsdk`` package, native v4 binding) for PX4-style vehicles.

``MavsdkBackend`` connects to one autopilot, reports its telemetry as ``bridge.backends``
events, and carries out the mission's commands: arm, disarm, take-off, land and return
through the action plugin; ``WriteParam`` through the param plugin (MAVSDK waits for PX4's
PARAM_VALUE), then the value read back (``get_param_*``) as a ``ParamEvent``;
``SetMode("guided")`` starts offboard (PX4's OFFBOARD) and
``SendSetPoint`` streams position plus velocity feed-forward and yaw through
``set_position_velocity_ned``, in the NED frame of home (the origin of PX4's local position).

Loss of offboard is an ``OffboardLost`` event in two cases: the flight mode leaves OFFBOARD
without our asking (PX4's own failsafe, the pilot's switch), or the mission's set-points stop
for ``setpoint_timeout_s`` (0.5 s, under PX4's COM_OF_LOSS_T of 1 s). MAVSDK repeats the last
set-point at 20 Hz by itself, so PX4 would never notice our silence and would hold a stale
point over a moving platform: the backend then stops offboard itself, and PX4 holds where it is.

This is the only module that imports ``mavsdk``.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Any

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.gripper import GripperAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw, VelocityNedYaw
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from bridge.backends.base import (
    NO_SIGNING,
    BackendError,
    BackendEvent,
    CommandDone,
    CommandFailed,
    HomeEvent,
    ModeEvent,
    OffboardLost,
    ParamEvent,
)
from bridge.backends.mavsdk_telemetry import TelemetryPump
from bridge.guidance.setpoint import SetPoint
from bridge.mission.commands import (
    Arm,
    Command,
    Disarm,
    Gripper,
    Land,
    MotorInterlock,
    Record,
    RequestStreams,
    ReturnHome,
    SendSetPoint,
    SetMode,
    Takeoff,
    WriteParam,
)
from protocol.geodesy import flat_earth_offset

OFFBOARD = "OFFBOARD"
WATCH_PERIOD_S = 0.05


def ned_of(sp: SetPoint, home: HomeEvent) -> tuple[Any, Any]:
    """MAVSDK's position and velocity set-points for ``sp`` in the NED frame of ``home``."""
    north, east = flat_earth_offset(home.lat_deg, home.lon_deg, sp.lat_deg, sp.lon_deg)
    down = home.alt_m - sp.alt_m
    yaw = sp.yaw_deg
    return (PositionNedYaw(north, east, down, yaw),
            VelocityNedYaw(sp.v_north_m_s, sp.v_east_m_s, sp.v_down_m_s, yaw))  # fmt: skip


class MavsdkBackend:
    """One vehicle through MAVSDK; see ``bridge.backends.base.VehicleBackend``."""

    name = "mavsdk"

    def __init__(
        self,
        setpoint_timeout_s: float = 0.5,
        queue_size: int = 4096,
        signing_key: bytes | None = None,
    ) -> None:
        if signing_key is not None:
            raise BackendError(NO_SIGNING)
        self.setpoint_timeout_s = setpoint_timeout_s
        self.queue: asyncio.Queue[BackendEvent] = asyncio.Queue(queue_size)
        self.dropped = 0
        self.pump = TelemetryPump(self._emit)
        self._mavsdk: Any = None
        self._action: Any = None
        self._offboard: Any = None
        self._gripper: Any = None
        self._param: Any = None
        self._tasks: list[asyncio.Task[None]] = []
        self._offboard_wanted = False
        self._last_setpoint_s: float | None = None

    # --- life cycle -------------------------------------------------------------------------

    async def connect(self, url: str, timeout_s: float = 20.0) -> None:
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        self._mavsdk = Mavsdk(config)
        try:
            await self._mavsdk.add_any_connection(url)
        except Exception as exc:
            await self.close()
            raise BackendError(f"cannot open {url}: {exc}") from None
        system = await self._mavsdk.first_autopilot(timeout_s=timeout_s)
        if system is None:
            await self.close()
            raise BackendError(f"no autopilot on {url} within {timeout_s:g} s")
        self._action, self._offboard = ActionAsync(system), OffboardAsync(system)
        self._gripper, self._param = GripperAsync(system), ParamAsync(system)
        loop = asyncio.get_running_loop()
        self._tasks = [loop.create_task(c) for c in self.pump.streams(TelemetryAsync(system))]
        self._tasks.append(loop.create_task(self._watch_offboard()))
        self.pump.on_mode = self._mode_changed

    async def close(self) -> None:
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        self._tasks = []
        if self._mavsdk is not None:
            self._mavsdk.destroy()
            self._mavsdk = None

    async def events(self) -> AsyncIterator[BackendEvent]:
        while True:
            yield await self.queue.get()

    def _emit(self, event: BackendEvent) -> None:
        if self.queue.full():
            self.queue.get_nowait()
            self.dropped += 1
        self.queue.put_nowait(event)

    def _now(self) -> float:
        return asyncio.get_running_loop().time()

    # --- commands ---------------------------------------------------------------------------

    async def execute(self, command: Command) -> None:
        if self._action is None:
            raise BackendError("not connected: call connect() first")
        if isinstance(command, SendSetPoint):
            await self._setpoint(command.setpoint)
            return
        if isinstance(command, Record | RequestStreams):
            return  # records are not sent; MAVSDK sets its own message rates
        if isinstance(command, MotorInterlock):
            self._failed(command, "no motor interlock through MAVSDK (a PX4 vehicle has none)")
            return
        if isinstance(command, WriteParam):
            await self._write_param(command)
            return
        if isinstance(command, SetMode) and command.mode == "follow":
            self._failed(command, "follow mode is flown through the pymavlink backend")
            return
        await self._run(type(command).__name__, self._call_for(command))

    def _call_for(self, command: Command) -> Callable[[], Awaitable[Any]]:
        a = self._action
        if isinstance(command, Arm):
            return lambda: a.arm()
        if isinstance(command, Disarm):
            return lambda: a.disarm()
        if isinstance(command, Takeoff):
            return lambda: self._takeoff(command.alt_m)
        if isinstance(command, Land):
            return self._leaving(a.land)
        if isinstance(command, ReturnHome):
            return self._leaving(a.return_to_launch)
        if isinstance(command, Gripper):
            g = self._gripper
            return (lambda: g.grab(1)) if command.grab else (lambda: g.release(1))
        if isinstance(command, SetMode):
            return self._mode_call(command)
        raise BackendError(f"command {type(command).__name__} has no MAVSDK call")

    def _mode_call(self, command: SetMode) -> Callable[[], Awaitable[Any]]:
        a = self._action
        calls: dict[str, Callable[[], Awaitable[Any]]] = {
            "guided": self.start_offboard,
            "hold": self._leaving(a.hold),
            "return": self._leaving(a.return_to_launch),
            "land": self._leaving(a.land),
        }
        return calls[command.mode]

    def _leaving(self, call: Callable[[], Awaitable[Any]]) -> Callable[[], Awaitable[Any]]:
        async def run() -> Any:
            self._offboard_wanted = False  # a mode we ask for is no loss
            return await call()

        return run

    async def _run(self, name: str, call: Callable[[], Awaitable[Any]]) -> None:
        try:
            await call()
        except Exception as exc:  # MAVSDK's ActionError, OffboardError, GripperError
            self._emit(CommandFailed(self._now(), name, _one_line(exc)))
            return
        self._emit(CommandDone(self._now(), name))

    def _failed(self, command: Command, reason: str) -> None:
        self._emit(CommandFailed(self._now(), type(command).__name__, reason))

    async def _write_param(self, command: WriteParam) -> None:
        """Set, then read back: the value PX4 holds is the mission's ``VehicleParam``."""
        p, name = self._param, command.name
        try:
            if command.integer:
                await p.set_param_int(name, round(command.value))
                value = float(await p.get_param_int(name))
            else:
                await p.set_param_float(name, command.value)
                value = float(await p.get_param_float(name))
        except Exception as exc:  # MAVSDK's ParamError
            self._emit(CommandFailed(self._now(), f"WriteParam {name}", _one_line(exc)))
            return
        self._emit(ParamEvent(self._now(), name, value))

    async def _takeoff(self, alt_m: float) -> None:
        await self._action.set_takeoff_altitude(alt_m)
        await self._action.takeoff()

    # --- offboard ---------------------------------------------------------------------------

    async def start_offboard(self) -> None:
        """Enter OFFBOARD; with no set-point yet, hold where the vehicle is."""
        if self._last_setpoint_s is None:
            await self._hold_here()
        await self._offboard.start()
        self._offboard_wanted = True
        self._last_setpoint_s = self._now()

    async def _hold_here(self) -> None:
        p, home = self.pump.position, self.pump.home
        if p is None or home is None:
            raise BackendError("no position or home yet: cannot start offboard")
        sp = SetPoint(self._now(), p.lat_deg, p.lon_deg, p.alt_m, yaw_deg=self.pump.heading_deg)
        await self._offboard.set_position_velocity_ned(*ned_of(sp, home))

    async def _setpoint(self, sp: SetPoint) -> None:
        home = self.pump.home
        if home is None:
            self._emit(CommandFailed(self._now(), "SendSetPoint", "no home position yet"))
            return
        if not all(map(math.isfinite, (sp.lat_deg, sp.lon_deg, sp.alt_m, sp.yaw_deg))):
            self._emit(CommandFailed(self._now(), "SendSetPoint", "set-point is not finite"))
            return
        self._last_setpoint_s = self._now()
        try:
            await self._offboard.set_position_velocity_ned(*ned_of(sp, home))
        except Exception as exc:
            self._emit(CommandFailed(self._now(), "SendSetPoint", _one_line(exc)))

    def _mode_changed(self, event: ModeEvent, previous: str | None) -> None:
        if previous == OFFBOARD and event.mode != OFFBOARD and self._offboard_wanted:
            self._offboard_wanted = False
            self._emit(OffboardLost(event.time_s, f"flight mode changed to {event.mode}"))

    async def _watch_offboard(self) -> None:
        while True:
            await asyncio.sleep(WATCH_PERIOD_S)
            last = self._last_setpoint_s
            if not self._offboard_wanted or last is None:
                continue
            quiet = self._now() - last
            if quiet >= self.setpoint_timeout_s:
                self._offboard_wanted = False
                self._emit(OffboardLost(self._now(), f"set-points stopped for {quiet:.1f} s"))
                with contextlib.suppress(Exception):
                    await self._offboard.stop()  # MAVSDK would repeat a stale one for ever


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:200]
