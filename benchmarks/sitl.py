"""Tracking on ArduPilot's own heli SITL beside the same bridge on ``deckhand sim heli``.

Both flights are the production path (``sim_vehicle.sitl.flight``): ``deckhand bridge`` and
``deckhand sim platform`` as subprocesses, the vehicle a process of its own (ArduPilot's
``arducopter-heli --model heli``, or ``deckhand sim heli --deck-from`` so its cargo rules
work), all at one ``--speedup``, the same course, speed, GPS and seed, the rig's defaults.
The error is the truth against the truth (``sim_vehicle.sitl.truth``): the hook from SIMSTATE
against the platform's true point, replayed from its seed, over every SIMSTATE sample (50 Hz)
of the bridge's descend, grab and release phases. Each DO_GRIPPER is judged by the cargo rules
on the same truth. The ratio printed is SITL over sim heli.

PX4 rows (issue 17): the same bridge with ``--flavor px4`` on PX4's own SITL with SIH
(``../shared/px4-sitl``, ``tests/sitl/px4_sitl.py``), one row per backend and mode, at real
time (MAVSDK keeps real time), the same course, speed and seed. SIH's truth
(HIL_STATE_QUATERNION on the ground-truth port, the vehicle's body) carries no clock, so it is
stamped on arrival on this machine's clock, the bridge's (``truth.judge_truth``).

Target (issues 14, 17): on the real autopilot at 2 m/s, RTK, rms < 5 cm and p95 < 10 cm;
the gap to it is printed per row.

    python benchmarks/sitl.py [--speedup 5] [--duration 900] [--course line] [--speed 2.0]
        [--seed 0] [--only sitl,heli,px4-pymavlink-offboard,px4-mavsdk-offboard]
        [--set KEY=VALUE ...]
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
from collections.abc import Callable
from pathlib import Path
from typing import Any

from gcs.demo.tracking import tracking_figures
from sim_vehicle.sitl.flight import DEMO_SETUP, PX4_RIG, Flight, start_sim_heli
from sim_vehicle.sitl.launch import BINARY, platform_home, start
from sim_vehicle.sitl.truth import Case, Flown, judge, judge_truth
from sim_vehicle.sitl.watch import Watch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sitl"))
from px4_sitl import Px4Sitl, px4_sitl_dir  # the tests' PX4 fixture

HOOK_M = 1.0  # the rig's default (bridge/rig.py), SIM_HOOK_M
TARGET_RMS_M, TARGET_P95_M = 0.05, 0.10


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


def fly_px4(
    backend: str, mode: str, case: Case, duration_s: float, work: Path, sets: list[str]
) -> dict[str, Any]:
    """One flight of ``deckhand bridge --flavor px4 --backend BACKEND --mode MODE`` on PX4's
    SITL at real time: its figures, checks and wall time."""
    package = px4_sitl_dir()
    if package is None:
        raise RuntimeError("no PX4 SITL package (shared/px4-sitl or DECKHAND_PX4_SITL_DIR)")
    work.mkdir(parents=True)
    home = platform_home(case.course)
    t0 = time.monotonic()
    extra = [a for kv in sets for a in ("--set", kv)]
    px4 = Px4Sitl(package, work)
    args = (*DEMO_SETUP, "--flavor", "px4", "--backend", backend, *PX4_RIG, *extra)
    flight = Flight(work, case, 1.0, px4.vehicle_url, bridge_args=args, mode=mode)
    px4.start(home)
    try:
        flight.start()
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline and flight.bridge and flight.bridge.poll() is None:
            time.sleep(0.5)
    finally:
        flight.stop()
        px4.stop()
    assert px4.truth is not None
    epoch = time.time() - time.monotonic()  # the truth's arrival on the bridge's clock
    truth = [(s.t + epoch, s.lat_deg, s.lon_deg, s.alt_m) for s in px4.truth.samples]
    flown = judge_truth(flight.db, truth, case, home, HOOK_M)
    return row(f"px4 {backend} {mode}", 1.0, flown, time.monotonic() - t0)


def px4_pymavlink_offboard(case: Case, duration_s: float, work: Path, sets: list[str]) -> Any:
    return fly_px4("pymavlink", "offboard", case, duration_s, work, sets)


def px4_mavsdk_offboard(case: Case, duration_s: float, work: Path, sets: list[str]) -> Any:
    return fly_px4("mavsdk", "offboard", case, duration_s, work, sets)


#: The PX4 rows, one function per (backend, mode), by the name ``--only`` takes.
PX4_ROWS: dict[str, Callable[[Case, float, Path, list[str]], dict[str, Any]]] = {
    "px4-pymavlink-offboard": px4_pymavlink_offboard,
    "px4-mavsdk-offboard": px4_mavsdk_offboard,
}
ROWS = ("sitl", "heli", *PX4_ROWS)


def gap(r: dict[str, Any]) -> str:
    """How far a row is from the target (rms < 5 cm, p95 < 10 cm): "met" or the excess."""
    if r["rms"] is None:
        return "no samples in the low phases"
    over = [
        f"{name} {cm(r[name] - limit)} cm over"
        for name, limit in (("rms", TARGET_RMS_M), ("p95", TARGET_P95_M))
        if not r[name] < limit
    ]
    return "target met" if not over else ", ".join(over)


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
    p.add_argument("--only", help=f"comma-separated rows, of {','.join(ROWS)} (default all)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a [mission] key for the bridge (deckhand bridge --set), e.g. lead_s=-0.02",
    )
    a = p.parse_args(argv)
    only = a.only.split(",") if a.only else list(ROWS)
    unknown = sorted(set(only) - set(ROWS))
    if unknown:
        p.error(f"--only: unknown rows {','.join(unknown)} (of {','.join(ROWS)})")
    if not BINARY.is_file() and "sitl" in only:
        print(f"benchmarks/sitl.py: no ArduPilot SITL at {BINARY}", file=sys.stderr)
        return 2
    case = Case(a.course, a.speed, "rtk", a.seed)
    print(
        f"case: {case.label()}; the true hook (SIMSTATE, PX4: SIH's truth) against the true point, "
        "descend..release"
    )
    work = Path(tempfile.mkdtemp(prefix="deckhand-sitl-bench-"))
    rows = []
    if a.speedups:
        for i, n in enumerate(float(x) for x in a.speedups.split(",")):
            rows.append(fly("sitl", case, n, a.duration, work / f"sitl-{i}", a.set))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
        print(table(rows))
        return 0
    for vehicle in ("sitl", "heli"):
        if vehicle in only:
            rows.append(fly(vehicle, case, a.speedup, a.duration, work / vehicle, a.set))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    for name, fly_row in PX4_ROWS.items():
        if name in only:
            rows.append(fly_row(case, a.duration, work / name, a.set))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    print(table(rows))
    by = {r["vehicle"]: r for r in rows}
    if by.get("sitl", {}).get("rms") and by.get("heli", {}).get("rms"):
        sitl, heli = by["sitl"], by["heli"]
        print(
            f"SITL / sim heli: rms {sitl['rms'] / heli['rms']:.2f}x, "
            f"p95 {sitl['p95'] / heli['p95']:.2f}x"
        )
    for r in rows:
        print(f"{r['vehicle']}: {gap(r)} (target rms < 5 cm, p95 < 10 cm)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
