"""Tracking on ArduPilot's own heli SITL beside the same bridge on ``deckhand sim heli``.

Both flights are the production path (``sim_vehicle.sitl.flight``): ``deckhand bridge`` and
``deckhand sim platform`` as subprocesses, the vehicle a process of its own (ArduPilot's
``arducopter-heli --model heli``, or ``deckhand sim heli --deck-from`` so its cargo rules
work), all at one ``--speedup``, the same course, speed, GPS and seed, the rig's defaults.
The error is the truth against the truth (``sim_vehicle.sitl.truth``): the hook from SIMSTATE
against the platform's true point, replayed from its seed, over every SIMSTATE sample (50 Hz)
of the bridge's descend, grab and release phases. Each DO_GRIPPER is judged by the cargo rules
on the same truth. The ratio printed is SITL over sim heli.

Target (issue 14): on the real autopilot at 2 m/s, RTK, rms < 5 cm and p95 < 10 cm.

    python benchmarks/sitl.py [--speedup 5] [--duration 900] [--course line] [--speed 2.0]
        [--seed 0] [--only sitl|heli] [--set KEY=VALUE ...]
    python benchmarks/sitl.py --speedups 1,5,10 --duration 200   # which speed-up is real time

``--speedups`` flies the SITL only, once per speed-up, for ``--duration`` simulated seconds
each (200 s: take-off and the first bucket's grab), and prints the figures side by side.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from gcs.demo.tracking import tracking_figures
from sim_vehicle.sitl.flight import DEMO_SETUP, Flight, start_sim_heli
from sim_vehicle.sitl.launch import BINARY, platform_home, start
from sim_vehicle.sitl.truth import Case, Flown, judge
from sim_vehicle.sitl.watch import Watch

HOOK_M = 1.0  # the rig's default (bridge/rig.py), SIM_HOOK_M


def fly(
    vehicle: str, case: Case, speedup: float, duration_s: float, work: Path, sets: list[str]
) -> dict[str, Any]:
    """One flight on ``vehicle`` (sitl or heli): its figures, checks and wall time."""
    work.mkdir(parents=True)
    home = platform_home(case.course)
    t0 = time.monotonic()
    extra = [a for kv in sets for a in ("--set", kv)]
    flight = Flight(work, case, speedup, "", bridge_args=(*DEMO_SETUP, *extra))
    if vehicle == "sitl":
        s = start(work / "sitl", speedup, home)
        flight.vehicle_url, stop_vehicle = s.url, s.stop
    else:
        proc, flight.vehicle_url, watch = start_sim_heli(work, speedup, home, flight.deck_port)
        stop_vehicle = proc.kill
    flight.start()
    try:
        if vehicle == "sitl":
            s.await_serial1()
            watch = Watch(s.watch_url)
        deadline = time.monotonic() + duration_s / speedup
        while time.monotonic() < deadline and flight.bridge and flight.bridge.poll() is None:
            time.sleep(0.5)
        heard = watch.close()
    finally:
        flight.stop()
        stop_vehicle()
    flown = judge(flight.db, heard, case, home, HOOK_M)
    return row(vehicle, speedup, flown, time.monotonic() - t0)


def row(vehicle: str, speedup: float, flown: Flown, wall_s: float) -> dict[str, Any]:
    figs = tracking_figures(flown.low_errors_m)
    along, cross, ekf = flown.low_along_m, flown.low_cross_m, flown.ekf_along_m
    return {
        "vehicle": vehicle,
        "speedup": speedup,
        "rms": figs["rms"],
        "p95": figs["p95"],
        "max": figs["max"],
        "samples": len(flown.low_errors_m),
        "along": mean(along),
        "along_sd": sd(along),
        "cross": mean(cross),
        "cross_sd": sd(cross),
        "ekf": mean(ekf),
        "delivered": flown.delivered,
        "grippers": len(flown.checks),
        "grippers_ok": sum(c.ok for c in flown.checks),
        "wall_s": wall_s,
    }


def mean(xs: list[float]) -> float:
    return sum(xs) / len(xs) if xs else math.nan


def sd(xs: list[float]) -> float:
    m = mean(xs)
    return math.sqrt(sum((x - m) ** 2 for x in xs) / len(xs)) if xs else math.nan


def cm(x: float | None) -> str:
    return "-" if x is None or math.isnan(x) else f"{100 * x:.1f}"


def table(rows: list[dict[str, Any]]) -> str:
    head = (
        "| vehicle | speedup | rms cm | p95 cm | max cm | along cm (mean, sd) "
        "| across cm (mean, sd) | autopilot's estimate along cm | samples | delivered "
        "| DO_GRIPPER on point | wall s |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [
        f"| {r['vehicle']} | {r['speedup']:g} | {cm(r['rms'])} | {cm(r['p95'])} | {cm(r['max'])} "
        f"| {cm(r['along'])}, {cm(r['along_sd'])} | {cm(r['cross'])}, {cm(r['cross_sd'])} "
        f"| {cm(r['ekf'])} | {r['samples']} | {r['delivered']}/4 "
        f"| {r['grippers_ok']}/{r['grippers']} | {r['wall_s']:.0f} |"
        for r in rows
    ]
    return "\n".join([head, *lines])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--speedup", type=float, default=5.0)
    p.add_argument("--speedups", help="comma-separated: fly the SITL at each (speed-up check)")
    p.add_argument("--duration", type=float, default=900.0, help="simulated seconds at most")
    p.add_argument("--course", default="line")
    p.add_argument("--speed", type=float, default=2.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--only", choices=("sitl", "heli"))
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a [mission] key for the bridge (deckhand bridge --set), e.g. lead_s=-0.02",
    )
    a = p.parse_args(argv)
    if not BINARY.is_file() and a.only != "heli":
        print(f"benchmarks/sitl.py: no ArduPilot SITL at {BINARY}", file=sys.stderr)
        return 2
    case = Case(a.course, a.speed, "rtk", a.seed)
    print(f"case: {case.label()}; the hook from SIMSTATE against the true point, descend..release")
    work = Path(tempfile.mkdtemp(prefix="deckhand-sitl-bench-"))
    rows = []
    if a.speedups:
        for i, n in enumerate(float(x) for x in a.speedups.split(",")):
            rows.append(fly("sitl", case, n, a.duration, work / f"sitl-{i}", a.set))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
        print(table(rows))
        return 0
    for vehicle in ("sitl", "heli"):
        if a.only in (None, vehicle):
            rows.append(fly(vehicle, case, a.speedup, a.duration, work / vehicle, a.set))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    print(table(rows))
    if len(rows) == 2 and rows[0]["rms"] and rows[1]["rms"]:
        print(
            f"SITL / sim heli: rms {rows[0]['rms'] / rows[1]['rms']:.2f}x, "
            f"p95 {rows[0]['p95'] / rows[1]['p95']:.2f}x"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
