"""The whole envelope: the demo on the virtual clock over courses, speeds, radios and flavours.

Each run is the whole system as ``deckhand demo --speedup 0`` flies it (both simulators on
loopback UDP links to one station, the pilot flying the four-bucket mission, RTK GPS), for one
case of the matrix (issue 13):

- course: ``line`` (straights and keyhole reversals of 6 m radius), ``circle`` (15 m),
  ``figure8`` (two 10 m circles) and ``loop`` (examples/field-loop.csv: straights and
  15 m corners);
- platform speed: 1.0, 1.5, 2.0, 2.5, 3.0 m/s;
- radio on the platform link: ``clean`` (57,600 baud only), ``loss2`` (2% of frames lost),
  ``lat100`` (100 ms of constant latency the bridge's configuration does not know of);
- flavour: ardupilot, px4; and a few seeds.

One row per run: buckets delivered, grab and place attempts, the tracking error (the true hook
against the true bucket point, every sample of descend, grab and release: the report's
``tracking_error_low_m``), alarm episodes (the report's ``alarm_episodes``, else the count of
alarms raised), the latency estimate (the report's ``latency_estimate_s``; '-' while there is
no estimator), mission time, buckets the simulator saw dropped off target, and how far the run
is from its target:

- a run "in the envelope" (steady turns within 12 deg/s at its speed; the line's reversals
  count as the envelope's reversals): 4/4 delivered, rms < 5 cm and p95 < 10 cm up to 2.5 m/s,
  rms < 8 cm at 3.0 m/s; a latency estimate within 15 ms of the truth (the fix's age when its
  TARGETS frame arrives, less the frame's 9.9 ms on the air that the bridge takes from the baud:
  the GPS's 50 ms and the radio's latency);
- a run that turns harder: 4/4 delivered, or a refusal with a reason (at least one alarm);
- every run: no bucket dropped.

Runs go to a pool of worker processes (2 by default; the machine is shared).

    python benchmarks/envelope.py [--quick] [--course NAME,...] [--speed M_S,...]
        [--radio NAME,...] [--flavor NAME,...] [--seed N,...] [--duration S] [--workers N]
        [--json FILE] [--list]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from itertools import product
from pathlib import Path
from typing import Any

from bridge import clock
from gcs.demo.run import DemoRun, run_demo
from gcs.demo.system import PLATFORM_BAUD, DemoOptions
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import build_course
from sim_vehicle.radio import RadioConfig

REPO = Path(__file__).resolve().parents[1]
COURSES = {"line": "line", "circle": "circle", "figure8": "figure8",
           "loop": str(REPO / "examples" / "field-loop.csv")}  # fmt: skip
SPEEDS = (1.0, 1.5, 2.0, 2.5, 3.0)
RADIOS: dict[str, dict[str, float]] = {
    "clean": {},
    "loss2": {"loss": 0.02},
    "lat100": {"latency_s": 0.1},
}
FLAVORS = ("ardupilot", "px4")
QUICK = {"speed": (1.0, 2.0, 3.0), "flavor": ("ardupilot",), "seed": (0,)}
MAX_STEADY_TURN_DEG_S = 12.0


@dataclass(frozen=True, slots=True)
class Case:
    """One run of the matrix."""

    course: str
    speed_m_s: float
    radio: str
    flavor: str
    seed: int

    def options(self) -> DemoOptions:
        radio = RadioConfig(baud=PLATFORM_BAUD, **RADIOS[self.radio])
        return DemoOptions(flavor=self.flavor, seed=self.seed, course=COURSES[self.course],
                           speed_m_s=self.speed_m_s, radio=radio, silence_s=None)  # fmt: skip

    def turn_deg_s(self) -> float:
        return build_course(COURSES[self.course]).max_turn_rate_deg_s(self.speed_m_s)

    def in_envelope(self) -> bool:
        return self.course == "line" or self.turn_deg_s() <= MAX_STEADY_TURN_DEG_S

    def latency_truth_s(self) -> float:
        """The age of a fix when its TARGETS frame arrives at the station, less the frame's
        own time on the line (the bridge's estimate leaves that to the baud)."""
        return PlatformConfig().gps_latency_s + RADIOS[self.radio].get("latency_s", 0.0)


def run_case(case: Case, duration_s: float = 600.0) -> dict[str, Any]:
    """Fly one case on the virtual clock; its row (the case, the figures, the misses)."""
    start = time.perf_counter()
    report = clock.run(run_demo(case.options(), DemoRun(duration_s=duration_s)), speedup=None)
    row = asdict(case) | figures(report)
    row |= {"turn_deg_s": round(case.turn_deg_s(), 1), "envelope": case.in_envelope(),
            "latency_truth_s": round(case.latency_truth_s(), 4),
            "wall_s": round(time.perf_counter() - start, 1)}  # fmt: skip
    row["misses"] = misses(row)
    return row


def figures(report: dict[str, Any]) -> dict[str, Any]:
    """The row's figures from a demo report (keys other slices add are read when present)."""
    cargo = report.get("simulator_cargo") or {}
    low = report.get("tracking_error_low_m") or report["tracking_error_m"]
    return {
        "delivered": report["buckets_delivered"],
        "grab_attempts": report["grab_attempts"],
        "place_attempts": report.get("place_attempts", cargo.get("releases", 0)),
        "rms_m": low["rms"],
        "p95_m": low["p95"],
        "max_m": low["max"],
        "alarm_episodes": report.get("alarm_episodes", report["alarms"]),
        "latency_estimate_s": report.get("latency_estimate_s"),
        "mission_s": report["mission_time_s"],
        "dropped": sorted(set(cargo.get("dropped", [])) | set(report.get("dropped", []))),
        "phase": report["phase"],
        "ended": report["ended"],
    }


def misses(row: dict[str, Any]) -> list[str]:
    """How far the row is from its target: one phrase per miss (empty: met)."""
    out = []
    if row["dropped"]:
        out.append(f"{len(row['dropped'])} dropped")
    if not row["envelope"]:
        if row["delivered"] < 4 and row["alarm_episodes"] == 0:
            out.append(f"{row['delivered']}/4, refused without a reason (ended in {row['phase']})")
        return out
    if row["delivered"] < 4:
        out.append(f"{row['delivered'] - 4} buckets (ended in {row['phase']})")
    fast = row["speed_m_s"] > 2.5
    for key, limit in (("rms_m", 0.08 if fast else 0.05), ("p95_m", None if fast else 0.10)):
        value = row[key]
        if limit is not None and value is not None and value >= limit:
            out.append(f"{key[:-2]} +{(value - limit) * 100:.1f} cm")
    est = row["latency_estimate_s"]
    if est is None:
        out.append("no latency estimate")
    elif abs(est - row["latency_truth_s"]) > 0.015:
        out.append(f"latency off {(est - row['latency_truth_s']) * 1000:+.0f} ms")
    return out


# --- the table ------------------------------------------------------------------------------

HEADER = (
    "| course | m/s | turn deg/s | radio | flavour | seed | delivered | grab/place | "
    "rms / p95 / max cm | alarms | latency est ms | mission s | dropped | from target |"
)


def _cm(x: float | None) -> str:
    return "-" if x is None else f"{x * 100:.1f}"


def table_line(row: dict[str, Any]) -> str:
    est = row["latency_estimate_s"]
    env = " (beyond)" if not row["envelope"] else " (rev)" if row["course"] == "line" else ""
    far = "; ".join(row["misses"]) or "met"
    return (
        f"| {row['course']} | {row['speed_m_s']:.1f} | {row['turn_deg_s']:.1f}{env} "
        f"| {row['radio']} | {row['flavor']} | {row['seed']} | {row['delivered']}/4 "
        f"| {row['grab_attempts']}/{row['place_attempts']} "
        f"| {_cm(row['rms_m'])} / {_cm(row['p95_m'])} / {_cm(row['max_m'])} "
        f"| {row['alarm_episodes']} | {'-' if est is None else f'{est * 1000:.0f}'} "
        f"| {row['mission_s']:.0f} | {len(row['dropped'])} | {far} |"
    )


def summary(rows: list[dict[str, Any]]) -> list[str]:
    """How many runs meet their targets, overall and by course and by radio."""
    inside = [r for r in rows if r["envelope"]]
    beyond = [r for r in rows if not r["envelope"]]
    out = [
        f"runs: {len(rows)}; in the envelope: {len(inside)}, meeting every target: "
        f"{sum(not r['misses'] for r in inside)}; turning harder: {len(beyond)}, delivering or "
        f"refusing with a reason and dropping none: {sum(not r['misses'] for r in beyond)}",
        f"buckets delivered: {sum(r['delivered'] for r in rows)}/{4 * len(rows)}; dropped off "
        f"target: {sum(len(r['dropped']) for r in rows)}; runs with a latency estimate: "
        f"{sum(r['latency_estimate_s'] is not None for r in rows)}",
    ]
    for axis in ("course", "radio", "speed_m_s", "flavor"):
        groups: dict[Any, list[dict[str, Any]]] = {}
        for r in rows:
            groups.setdefault(r[axis], []).append(r)
        parts = [
            f"{k}: {sum(r['delivered'] == 4 for r in g)}/{len(g)} 4/4, "
            f"{sum(len(r['dropped']) for r in g)} dropped"
            for k, g in groups.items()
        ]
        out.append(f"by {axis}: " + "; ".join(parts))
    return out


# --- the command line -----------------------------------------------------------------------


def cases(args: argparse.Namespace) -> list[Case]:
    """The matrix the arguments pick (``--quick``: fewer speeds, one flavour, one seed)."""
    quick: dict[str, Iterable[Any]] = QUICK if args.quick else {}
    pick = {
        "course": args.course or tuple(COURSES),
        "speed": args.speed or quick.get("speed", SPEEDS),
        "radio": args.radio or tuple(RADIOS),
        "flavor": args.flavor or quick.get("flavor", FLAVORS),
        "seed": args.seed or quick.get("seed", (0, 1, 2)),
    }
    return [Case(c, s, r, f, n) for c, s, r, f, n in product(*pick.values())]


def _names(known: Iterable[str]) -> Any:
    def parse(text: str) -> tuple[str, ...]:
        names = tuple(t.strip() for t in text.split(",") if t.strip())
        bad = [n for n in names if n not in known]
        if bad or not names:
            raise argparse.ArgumentTypeError(f"choose from {', '.join(known)}")
        return names

    return parse


def _numbers(kind: type) -> Any:
    return lambda text: tuple(kind(t) for t in text.split(",") if t.strip())


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="speeds 1.0, 2.0, 3.0; ardupilot; seed 0")
    p.add_argument("--course", type=_names(COURSES), help="courses (default all)")
    p.add_argument("--speed", type=_numbers(float), help="speeds in m/s (1.0-3.0)")
    p.add_argument("--radio", type=_names(RADIOS), help="radios (default all)")
    p.add_argument("--flavor", type=_names(FLAVORS), help="flavours (default both)")
    p.add_argument("--seed", type=_numbers(int), help="seeds (default 0,1,2)")
    p.add_argument("--duration", type=float, default=600.0, help="simulated s per run (600)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (2)")
    p.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    p.add_argument("--list", action="store_true", help="print the cases and exit")
    return p


def run_all(todo: list[Case], duration_s: float, workers: int) -> list[dict[str, Any]]:
    """Every case in a pool of ``workers`` processes; rows in the cases' order."""
    rows: dict[Case, dict[str, Any]] = {}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_case, c, duration_s): c for c in todo}
        for fut in as_completed(futures):
            case = futures[fut]
            rows[case] = fut.result()
            print(f"[{len(rows)}/{len(todo)}] {table_line(rows[case])}", file=sys.stderr)
    return [rows[c] for c in todo]


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    todo = cases(args)
    bad = [s for s in {c.speed_m_s for c in todo} if not 0.5 <= s <= 4.0]
    if bad or args.workers < 1 or not args.duration > 0:
        print("envelope.py: error: speeds 0.5-4.0 m/s, workers >= 1, duration > 0", file=sys.stderr)
        return 2
    if args.list:
        for c in todo:
            print(c)
        return 0
    rows = run_all(todo, args.duration, args.workers)
    print(HEADER)
    print("|" + "---|" * (HEADER.count("|") - 1))
    for row in rows:
        print(table_line(row))
    print()
    for line in summary(rows):
        print(line)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0 if all(not r["misses"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
