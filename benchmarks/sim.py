"""How much faster than real time the simulators run, on one core.

Each subject is a function that simulates ``seconds`` of time and returns a ``Row``; the
table prints each one's speed as a ratio against real time (the peer every simulator is held
to) and against the clock's own cost per step, measured in the same run. The requirement for
each subject is in its row: the platform alone must run at least 200 times faster than real
time.

    python benchmarks/sim.py [--seconds 120] [--check]

Add a subject by writing ``def bench_<name>(seconds: float) -> Row`` and listing it in
``SUBJECTS``.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from bridge import clock

REPEATS = 3

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))


@dataclass(frozen=True, slots=True)
class Row:
    """One measurement: ``sim_s`` of simulated time took ``wall_s`` seconds on one core."""

    subject: str
    sim_s: float
    wall_s: float
    required_x: float | None = None

    @property
    def factor(self) -> float:
        return self.sim_s / self.wall_s

    @property
    def verdict(self) -> str:
        if self.required_x is None:
            return ""
        return "ok" if self.factor >= self.required_x else "TOO SLOW"


def _timed(subject: str, seconds: float, body: Callable[[], None], required: float | None) -> Row:
    """The best of ``REPEATS`` runs, in CPU time of this process (one core, whatever the
    machine's load: others' processes would otherwise count against us)."""
    best = float("inf")
    for _ in range(REPEATS):
        t0 = time.process_time()
        body()
        best = min(best, time.process_time() - t0)
    return Row(subject, seconds, best, required)


# --- subjects ---------------------------------------------------------------------------------


def bench_clock(seconds: float) -> Row:
    """The peer: ``clock.every`` at the platform's 200 Hz with an empty step."""

    async def main() -> None:
        task = asyncio.ensure_future(clock.every(1 / 200, lambda now: None))
        await asyncio.sleep(seconds)
        task.cancel()

    return _timed(
        "clock.every at 200 Hz, empty step", seconds, lambda: clock.run(main(), None), None
    )


def bench_platform_core(seconds: float) -> Row:
    """The platform's physics, GPS and controller stepped in a plain loop."""
    from sim_vehicle.platform.world import PlatformSim

    def body() -> None:
        sim = PlatformSim()
        dt = sim.dt_s
        for k in range(round(seconds / dt)):
            sim.step(k * dt)

    return _timed("platform: PlatformSim.step loop", seconds, body, None)


def bench_platform(seconds: float) -> Row:
    """The platform as it runs: the runner on the virtual clock, a helicopter and a ground
    station link, both through the 57,600 baud radio model."""
    from sim_vehicle.platform.runner import PlatformRunner, Port

    sink: list[bytes] = []

    async def main() -> None:
        runner = PlatformRunner([Port("heli", sink.append), Port("gs", sink.append)])
        await runner.run(seconds)

    return _timed(
        "platform: runner, 2 links, radio", seconds, lambda: clock.run(main(), None), 200.0
    )


def bench_heli(seconds: float) -> Row:
    """The helicopter alone: 250 Hz physics and autopilot, MAVLink ticks (sim_heli.py)."""
    from sim_heli import heli_factor

    return Row("helicopter (dynamics, autopilot, MAVLink)", seconds, seconds / heli_factor(seconds))


def bench_heli_and_platform(seconds: float) -> Row:
    """The helicopter tracking the moving platform's grab point, both stepped together."""
    from sim_heli import both_factor

    return Row("helicopter + platform", seconds, seconds / both_factor(seconds), 50.0)


SUBJECTS: list[Callable[[float], Row]] = [
    bench_clock,
    bench_platform_core,
    bench_platform,
    bench_heli,
    bench_heli_and_platform,
]


def print_table(rows: list[Row]) -> None:
    peer = rows[0]
    print(f"{'subject':<40} {'sim s':>7} {'time s':>7} {'x real time':>12} {'need':>6}  verdict")
    for r in rows:
        need = f"{r.required_x:g}" if r.required_x else "-"
        cols = f"{r.sim_s:7.0f} {r.wall_s:7.3f} {r.factor:12.0f} {need:>6}"
        print(f"{r.subject:<40} {cols}  {r.verdict}")
    for r in rows[1:]:
        share = peer.wall_s / r.wall_s * 100
        print(f"  {r.subject}: the clock's own stepping is {share:.0f}% of its time")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--seconds", type=float, default=120.0, help="simulated seconds per subject")
    p.add_argument("--check", action="store_true", help="exit 1 if a subject is too slow")
    args = p.parse_args(argv)
    rows = [bench(args.seconds) for bench in SUBJECTS]
    print_table(rows)
    slow = [r for r in rows if r.verdict == "TOO SLOW"]
    return 1 if args.check and slow else 0


if __name__ == "__main__":
    sys.exit(main())
