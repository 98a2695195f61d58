"""The console's cost: headless over the demo at real time, with input at 20 Hz.

    python benchmarks/console.py               # 30 s with the console, 30 s without
    python benchmarks/console.py --seconds 3   # a CI-size run, figures not judged

The demo (both simulators, the station, the pilot and the recorder) runs in this process at
real time, so the process's CPU share (``time.process_time`` over wall time, as a share of one
core) includes them: the same run is measured twice, with the console (Textual's ``run_test``
at 160x48, keys pressed at 20 Hz: zoom in, zoom out, centre, which all redraw the map) and
without it, and the difference is the console's own share (target under 20% of a core). The
refresh rate is counted two ways: the console's ticks (``app.frames``, one per view pulled from
the backend) and the screen updates Textual actually produced (its ``_display`` calls with an
update; each update is also rendered to terminal bytes here, as a real terminal would need,
since the headless driver skips that). Target: at least 10 updates a second.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bridge import clock
from gcs.demo.run import DemoContext, DemoRun, run_demo
from gcs.demo.system import DemoOptions

KEYS = (("plus", "+"), ("minus", "-"), ("c", "c"))
INPUT_HZ = 20.0
WARMUP_S = 2.0


@dataclass(slots=True)
class Figures:
    cpu_share: float = 0.0
    wall_s: float = 0.0
    frames: int = 0
    updates: int = 0
    update_bytes: int = 0
    keys: int = 0


def count_updates(app: Any, fig: Figures) -> None:
    """Count the screen updates; render each to terminal bytes (the headless driver does not)."""
    from textual._compositor import CompositorUpdate

    display = app._display

    def counted(screen: Any, renderable: Any) -> None:
        if renderable is not None:
            fig.updates += 1
            if isinstance(renderable, CompositorUpdate):
                fig.update_bytes += len(renderable.render_segments(app.console))
        display(screen, renderable)

    app._display = counted


async def with_console(ctx: DemoContext, seconds: float, fig: Figures) -> None:
    from textual import events

    from gcs.console.app import make_app
    from gcs.demo.console import demo_backend

    backend = demo_backend(ctx)
    backend.start()
    app = make_app(backend)
    async with app.run_test(size=(160, 48)):
        count_updates(app, fig)
        await asyncio.sleep(WARMUP_S)
        frames0, updates0 = app.frames, fig.updates
        fig.update_bytes = 0
        cpu0, wall0 = time.process_time(), time.monotonic()
        period, k = 1.0 / INPUT_HZ, 0
        while time.monotonic() - wall0 < seconds:
            key, char = KEYS[k % len(KEYS)]
            app.post_message(events.Key(key, char))  # as a terminal's input arrives: no waiting
            k += 1
            await asyncio.sleep(max(0.0, wall0 + k * period - time.monotonic()))
        fig.wall_s = time.monotonic() - wall0
        fig.cpu_share = (time.process_time() - cpu0) / fig.wall_s
        fig.frames, fig.updates, fig.keys = app.frames - frames0, fig.updates - updates0, k
    await backend.stop()


async def without_console(ctx: DemoContext, seconds: float, fig: Figures) -> None:
    await asyncio.sleep(WARMUP_S)
    cpu0, wall0 = time.process_time(), time.monotonic()
    await asyncio.sleep(seconds)
    fig.wall_s = time.monotonic() - wall0
    fig.cpu_share = (time.process_time() - cpu0) / fig.wall_s


def measure(seconds: float, console: bool) -> Figures:
    fig = Figures()

    async def run(ctx: DemoContext) -> None:
        await (with_console if console else without_console)(ctx, seconds, fig)

    clock.run(run_demo(DemoOptions(), DemoRun(console=run)), speedup=1.0)
    return fig


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=30.0, help="length of each run (30)")
    args = p.parse_args(argv)
    on = measure(args.seconds, console=True)
    off = measure(args.seconds, console=False)
    own = on.cpu_share - off.cpu_share
    print(f"console over the demo, {on.wall_s:.1f} s at real time, {on.keys} keys at 20 Hz:")
    print(f"  CPU, whole process with the console: {on.cpu_share:6.1%} of one core")
    print(f"  CPU, the same demo without it:       {off.cpu_share:6.1%} of one core")
    print(f"  CPU, the console's own share:        {own:6.1%} of one core (target < 20%)")
    print(f"  console ticks:  {on.frames / on.wall_s:5.1f} per second")
    print(
        f"  screen updates: {on.updates / on.wall_s:5.1f} per second (target >= 10), "
        f"{on.update_bytes / on.wall_s / 1000:.1f} kB/s of terminal output"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
