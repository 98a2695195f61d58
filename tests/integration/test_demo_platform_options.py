"""The demo's platform and radio options reach the simulation, over real loopback sockets.

Each run is the whole demo on the virtual clock for a few simulated seconds; what the station
stamped on arrival and what the platform simulator did are kept beside the report. Misuse of
the options is one line and exit status 2; the command line reaches the same options on the
scaled (real-time) clock.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import math
import statistics
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from demo_helpers import run_virtual

from bridge.station.events import PlatformMessage
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import PLATFORM_BAUD, DemoOptions
from protocol import Status, Targets
from sim_vehicle.radio import RadioConfig

FIELD_LOOP = str(Path(__file__).resolve().parents[2] / "examples" / "field-loop.csv")


@dataclass
class Seen:
    """What one run showed: arrival stamps, the platform's fixes and its car."""

    report: dict[str, Any] = field(default_factory=dict)
    targets_t: list[float] = field(default_factory=list)
    fix_types: set[int] = field(default_factory=set)
    headings_deg: list[float] = field(default_factory=list)
    speeds_m_s: list[float] = field(default_factory=list)
    start_ne: tuple[float, float] = (0.0, 0.0)


def fly(seconds: float, **options: Any) -> Seen:
    """The demo for ``seconds`` of virtual time with ``options``; what the run showed."""
    seen = Seen()

    async def watch(ctx: DemoContext) -> None:
        sub = ctx.system.station.subscribe("test", kinds=[PlatformMessage], maxsize=100_000)
        sim = ctx.system.platform.sim
        seen.start_ne = sim.course.path.start()[:2]
        while True:
            await asyncio.sleep(0.5)
            seen.headings_deg.append(sim.true_heading_deg())
            seen.speeds_m_s.append(sim.car.speed_m_s)
            for event in sub.drain():
                if isinstance(event, PlatformMessage) and isinstance(event.msg, Targets):
                    seen.targets_t.append(event.t)
                elif isinstance(event, PlatformMessage) and isinstance(event.msg, Status):
                    seen.fix_types.add(event.msg.fix_type)

    opts = DemoOptions(silence_s=None, **options)
    seen.report = run_virtual(opts, DemoRun(duration_s=seconds, script=watch))
    return seen


def off_deg(heading: float, ref: float) -> float:
    """How far a heading is from another, either way round (degrees)."""
    return abs((heading - ref + 180.0) % 360.0 - 180.0)


def radio(**kw: float) -> RadioConfig:
    return RadioConfig(baud=PLATFORM_BAUD, **kw)


@pytest.fixture(scope="module")
def plain() -> Seen:
    return fly(12.0)


@pytest.mark.timeout(120)
def test_radio_latency_delays_every_frame_by_that_much_at_the_station(plain: Seen) -> None:
    late = fly(12.0, radio=radio(latency_s=0.1))
    n = min(len(plain.targets_t), len(late.targets_t))
    assert n > 150
    delays = [b - a for a, b in zip(plain.targets_t[:n], late.targets_t[:n], strict=True)]
    assert statistics.median(delays) == pytest.approx(0.1, abs=1e-3)
    assert max(abs(d - 0.1) for d in delays) < 2e-3
    assert late.report["case"]["radio"]["latency_s"] == 0.1


@pytest.mark.timeout(120)
def test_radio_loss_loses_about_that_fraction_and_jitter_spreads_arrivals(plain: Seen) -> None:
    lossy = fly(60.0, radio=radio(loss=0.05, jitter_s=0.03))
    link = lossy.report["platform_link"]
    assert link["sent"] > 1200
    assert 1 - link["received"] / link["sent"] == pytest.approx(0.05, abs=0.015)
    assert link["seq_gaps"] > 30
    clean = plain.report["platform_link"]
    assert clean["sent"] - 5 <= clean["received"]  # none lost without the option

    def spread(ts: list[float]) -> float:
        return statistics.pstdev(b - a for a, b in itertools.pairwise(ts))

    assert spread(plain.targets_t[20:]) < 1e-3  # the 20 Hz grid, to the baud's serialisation
    assert spread(lossy.targets_t[20:]) > 5e-3


@pytest.mark.timeout(120)
def test_bursts_hand_the_station_frames_in_batches(plain: Seen) -> None:
    bursty = fly(12.0, radio=radio(burst_s=0.5))
    gaps = [b - a for a, b in itertools.pairwise(bursty.targets_t)]
    together = sum(g < 1e-3 for g in gaps)
    assert together > 0.8 * len(gaps)  # most frames arrive with others, at the same moment
    assert min(g for g in gaps if g > 1e-3) > 0.4


@pytest.mark.timeout(120)
def test_course_speed_and_gps_reach_the_platform(plain: Seen) -> None:
    circle = fly(12.0, course="circle", speed_m_s=2.5, gps="float")
    assert plain.fix_types == {6} and circle.fix_types == {5}
    # The line is straight for its first 15 m; the circle turns at 2.5/15 rad/s from the start.
    assert max(off_deg(h, 0.0) for h in plain.headings_deg) < 1.5
    turned = (circle.headings_deg[-1] - circle.headings_deg[0]) % 360.0
    assert 60.0 < turned < 130.0
    assert statistics.mean(circle.speeds_m_s[-6:]) == pytest.approx(2.5, abs=0.05)
    assert statistics.mean(plain.speeds_m_s[-6:]) == pytest.approx(2.0, abs=0.05)
    assert circle.report["case"] | {"radio": None} == {
        "course": "circle", "speed_m_s": 2.5, "gps": "float", "seed": 0, "radio": None,
    }  # fmt: skip


@pytest.mark.timeout(120)
def test_a_waypoint_file_is_the_course_driven(plain: Seen) -> None:
    loop = fly(6.0, course=FIELD_LOOP)
    # The loop's first edge runs from (-30, -20) to (30, -25) north/east, after a 15 m corner.
    assert loop.start_ne == pytest.approx((-14.0, -21.3), abs=0.1)
    edge_deg = math.degrees(math.atan2(-5.0, 60.0)) % 360.0  # 355.2
    assert max(off_deg(h, edge_deg) for h in loop.headings_deg) < 1.5


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--speed", "0.2"], "--speed must be 0.5-4 m/s"),
        (["--speed", "4.5"], "--speed must be 0.5-4 m/s"),
        (["--radio-loss", "0.9"], "--radio-loss must be 0-0.5"),
        (["--radio-latency", "-0.1"], "--radio-latency must be 0-1 s"),
        (["--radio-jitter", "nan"], "--radio-jitter must be"),
        (["--course", "no-such-course.csv"], "--course: cannot read course file"),
        (["--gps", "rtk2"], "invalid choice"),
    ],
)
def test_platform_option_misuse_is_one_line_and_exit_2(
    python_exe: str, tmp_path: Path, args: list[str], named: str
) -> None:
    db = tmp_path / "never.sqlite"
    proc = subprocess.run(
        [python_exe, "-m", "gcs.cli", "demo", "--headless", "--db", f"sqlite:///{db}", *args],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=tmp_path,
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and named in proc.stderr
    assert not db.exists()


@pytest.mark.timeout(90)
def test_the_options_reach_the_demo_on_the_scaled_clock(python_exe: str, tmp_path: Path) -> None:
    out = tmp_path / "report.json"
    cmd = [
        python_exe, "-m", "gcs.cli", "demo", "--headless", "--speedup", "4", "--duration", "6",
        "--course", FIELD_LOOP, "--speed", "1.5", "--gps", "dgps", "--radio-loss", "0.05",
        "--radio-latency", "0.1", "--radio-jitter", "0.02", "--seed", "2",
        "--db", f"sqlite:///{tmp_path / 'd.sqlite'}", "--report", str(out),
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=80)
    assert proc.returncode == 1, proc.stderr  # six seconds deliver nothing
    report = json.loads(out.read_text())
    assert report["case"] == {
        "course": FIELD_LOOP, "speed_m_s": 1.5, "gps": "dgps", "seed": 2,
        "radio": {"baud": PLATFORM_BAUD, "loss": 0.05, "ber": 0.0, "latency_s": 0.1,
                  "jitter_s": 0.02, "burst_s": 0.0},
    }  # fmt: skip
    assert report["platform_link"]["received"] > 50
