"""The helicopter's telemetry before any start: the pilot asks for the streams as soon as it
hears the vehicle, so the console shows height, battery, GPS and a message rate above the
heartbeat's 1 msg/s, and the map shows the helicopter, with the mission still idle (the
demo's console over both simulators, on the virtual clock)."""

from __future__ import annotations

import io
from typing import Any

import pytest
from console_run import run_console, until
from rich.console import Console
from rich.table import Table
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole
from gcs.console.tables import heli_table
from gcs.console.widgets.platform_map import PlatformMap
from gcs.demo.run import DemoContext

pytestmark = pytest.mark.timeout(120)


def text_of(table: Table) -> str:
    console = Console(width=46, record=True, file=io.StringIO())
    console.print(table)
    return console.export_text()


def test_telemetry_is_shown_before_the_mission_is_started() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        station = ctx.system.station
        t0 = station.now()

        def heard() -> bool:
            h = app.backend.view().heli
            return None not in (h.rel_alt_m, h.battery_pct, h.gps_fix, h.position)

        await until(ctx, app, heard, 20)
        t_heard = station.now()
        await until(ctx, app, lambda: station.now() >= t_heard + 3.0, 10)  # a rate to measure
        app.tick()
        await keys.pause()
        view = app.backend.view()
        seen["phase"] = ctx.system.pilot.mission.phase.value
        seen["heard_at_s"] = t_heard - t0
        seen["heli"] = view.heli
        seen["vehicle_rate"] = next(lk.msgs_per_s for lk in view.links if lk.role == "vehicle")
        seen["map"] = str(app.main.query_one(PlatformMap).render()).splitlines()[:-1]
        seen["panel"] = text_of(heli_table(view))

    run_console(script)
    assert seen["phase"] == "idle"
    assert seen["heard_at_s"] < 5.0
    heli = seen["heli"]
    assert heli.battery_pct is not None and heli.battery_v is not None
    assert heli.gps_fix is not None and heli.gps_sats is not None
    assert heli.rel_alt_m is not None and abs(heli.rel_alt_m) < 1.0
    rows = {line.split()[0]: line for line in seen["panel"].splitlines() if line.strip()}
    assert f"{heli.battery_pct:.0f}% {heli.battery_v:.1f} V" in rows["bat/gps"]
    assert f"{heli.gps_sats} sat" in rows["bat/gps"]
    assert f"{heli.rel_alt_m:.2f} m" in rows["height"] and " - " not in rows["height"]
    assert seen["vehicle_rate"] > 10.0
    assert any("H" in line for line in seen["map"])  # the map's marker (or its edge arrow)
