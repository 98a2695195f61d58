"""Tracking error with latency compensation on and off, in one run on the same course and seed.

The whole system as the demo runs it (both simulators on loopback UDP links to one station,
the pilot flying the four-bucket mission, the 57,600-baud radio model, RTK GPS, the platform at
2 m/s on its default line course), on the virtual clock, once with deckhand's prediction and
once without it (the last TARGETS taken as it is). The error is the horizontal distance between
the simulated hook and the simulator's true bucket point, sampled at 20 Hz:

- "aligned..releasing": the demo report's figure (align phase within the align tolerance,
  descend, grab, release);
- "descend..release": the low phases only (the hook near the deck).


Targets (issue 6): rms under 5 cm and p95 under 10 cm with compensation, and at least twice
better than without. The peer is the same system without compensation; the ratio is printed.

Issue 7's column: on the same course and seed, the autopilots' own follow modes fed our
FOLLOW_TARGET (the guidance's set-points, ``--mode follow``) instead of our set-points:
ArduPilot FOLLOW (each target used with its timestamp and velocity) and PX4
AUTO.FOLLOW_TARGET (a new target fused at most every 500 ms). Their ratio to our guidance is
what tells an operator why to use deckhand's guidance; the ratios are over the low phases
(descend..release, the hook near the deck), where every mode's samples are taken alike.

    python benchmarks/tracking.py [ardupilot|px4] [SEED] [SECONDS]
"""

from __future__ import annotations

import sys
import time
from typing import Any

from bridge import clock
from bridge.mission.config import Control
from gcs.demo.run import DemoRun, run_demo
from gcs.demo.system import DemoOptions
from gcs.demo.tracking import LOW_PHASES, tracking_figures


def low_figures(
    flavor: str, seed: int, compensate: bool, seconds: float, control: Control = "setpoints"
) -> tuple[Any, Any]:
    """(report, figures over the low phases and over the legs), from the tracker's samples."""
    options = DemoOptions(
        flavor=flavor, seed=seed, compensate=compensate, silence_s=None, control=control
    )
    holder: dict[str, Any] = {}

    async def keep(ctx: Any) -> None:
        holder["tracker"] = ctx.system.tracker

    start = time.perf_counter()
    report = clock.run(run_demo(options, DemoRun(duration_s=seconds, script=keep)), speedup=None)
    report["wall_s"] = time.perf_counter() - start
    tracker = holder["tracker"]
    low = [e for p in LOW_PHASES for e in tracker.by_phase.get(p, [])]
    extra = {"n": len(low), "n_aligned": len(tracker.errors_m)}
    return report, tracking_figures(low) | extra


def _cm(x: float | None) -> str:
    return "   -  " if x is None else f"{x * 100:6.1f}"


#: (label, flavour or None for the one asked for, compensation, control)
RUNS: tuple[tuple[str, str | None, bool, Control], ...] = (
    ("ours, compensated  ", None, True, "setpoints"),
    ("ours, uncompensated", None, False, "setpoints"),
    ("ArduPilot FOLLOW   ", "ardupilot", True, "follow"),
    ("PX4 FOLLOW_TARGET  ", "px4", True, "follow"),
)


def main() -> int:
    flavor = sys.argv[1] if len(sys.argv) > 1 else "ardupilot"
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 500.0
    rows = []
    for label, fl, compensate, control in RUNS:
        report, low = low_figures(fl or flavor, seed, compensate, seconds, control)
        rows.append((label, report, low))
    print(f"tracking error, our guidance on {flavor}, seed {seed}, line course at 2 m/s, RTK GPS, "
          "57600 baud")  # fmt: skip
    print("flown by             | aligned..releasing rms p95 max (cm) | descend..release rms p95 "
          "(cm) | samples     | buckets | mission s | wall s")  # fmt: skip
    for label, report, low in rows:
        a = report["tracking_error_m"]
        print(
            f"{label}  | {_cm(a['rms'])} {_cm(a['p95'])} {_cm(a['max'])}              "
            f"| {_cm(low['rms'])} {_cm(low['p95'])}                 "
            f"| {low['n_aligned']:5d}/{low['n']:<5d} "
            f"| {report['buckets_delivered']}       | {report['mission_time_s']:7.1f}   "
            f"| {report['wall_s']:5.1f}"
        )
    on, off = rows[0][1]["tracking_error_m"], rows[1][1]["tracking_error_m"]
    ours = rows[0][2]
    for label, _report, low in rows[2:]:
        if ours["rms"] and low["rms"] and ours["p95"] and low["p95"]:
            print(
                f"{label.strip()} fed our FOLLOW_TARGET / our guidance, descend..release: "
                f"rms {low['rms'] / ours['rms']:.1f}x, p95 {low['p95'] / ours['p95']:.1f}x"
            )
    ok = on["rms"] is not None and on["rms"] < 0.05 and on["p95"] < 0.10
    ratio = None
    if on["rms"] and off["rms"]:
        ratio = off["rms"] / on["rms"]
        print(f"without / with compensation (rms): {ratio:.1f}x (target >= 2x)")
    print(f"targets rms < 5 cm and p95 < 10 cm with compensation: {'met' if ok else 'NOT met'}")
    return 0 if ok and ratio is not None and ratio >= 2 else 1


if __name__ == "__main__":
    sys.exit(main())
