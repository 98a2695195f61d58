"""What ``deckhand sim platform`` does: build the run from its options, open links, run.

``prepare`` checks everything that can be checked before any link is opened (URLs, course
file, parameter ranges) and raises ``ValueError`` with a one-line message; ``execute`` opens
the links, runs the platform on the chosen clock and reports one line per link at the end.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
from dataclasses import dataclass
from typing import TextIO

from bridge import clock
from bridge.links import Link, LinkOpenError, LinkUrl, make_link, parse_link_url
from bridge.rig import FIX_LATENCY_S
from protocol.geodesy import local_offset
from sim_vehicle.gps import QUALITIES
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.controller import ControllerConfig, Role
from sim_vehicle.platform.courses import Course, build_course
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.platform.survey_script import SurveyScript
from sim_vehicle.radio import RadioConfig


@dataclass(frozen=True, slots=True)
class PlatformOptions:
    """The command line's choices, parsed but not yet checked."""

    heli_urls: tuple[str, ...] = ()
    gs_urls: tuple[str, ...] = ()
    course: str = "line"
    speed_m_s: float = 2.0
    gps: str = "rtk"
    gps_latency_s: float = FIX_LATENCY_S
    dropouts: tuple[tuple[float, float], ...] = ()
    baud: int = 57600
    ber: float = 0.0
    loss: float = 0.0
    latency_s: float = 0.0
    speedup: float | None = 1.0
    seed: int = 0
    duration_s: float | None = None
    survey_dwell_s: float | None = None
    survey_start_s: float = 0.0
    seq_scope: str = "link"
    takeoff_latlon: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class Setup:
    """A checked run: the links to open and everything the runner needs."""

    options: PlatformOptions
    urls: tuple[tuple[Role, LinkUrl], ...]
    config: PlatformConfig
    course: Course
    radio: RadioConfig


def prepare(options: PlatformOptions) -> Setup:
    """Check the options; ``ValueError`` (one line) for anything wrong."""
    o = options
    urls: list[tuple[Role, LinkUrl]] = [("heli", parse_link_url(u, o.baud)) for u in o.heli_urls]
    urls += [("gs", parse_link_url(u, o.baud)) for u in o.gs_urls]
    serial = [u for _, u in urls if u.real_time]  # a pseudo-terminal is simulated
    if serial and o.speedup != 1.0:
        raise ValueError(
            f"--speedup is for simulation on network links only: {serial[0]} is serial"
        )
    radio = RadioConfig(baud=o.baud, ber=o.ber, loss=o.loss, latency_s=o.latency_s)
    if o.seq_scope not in ("link", "sender"):
        raise ValueError(f"sequence scope must be link or sender, got {o.seq_scope!r}")
    controller = ControllerConfig(seq_scope="link" if o.seq_scope == "link" else "sender")
    course = build_course(o.course)
    config = PlatformConfig(
        controller=controller,
        speed_m_s=o.speed_m_s,
        gps=o.gps,
        gps_latency_s=o.gps_latency_s,
        seed=o.seed,
        takeoff_ne_m=_takeoff(o.takeoff_latlon, course),
    )
    if o.survey_dwell_s is not None and o.survey_dwell_s <= 0:
        raise ValueError(f"survey dwell must be positive, got {o.survey_dwell_s:g}")
    return Setup(o, tuple(urls), config, course, radio)


def _takeoff(latlon: tuple[float, float] | None, course: Course) -> tuple[float, float] | None:
    """The take-off point in the course's local frame; it must be near the course."""
    if latlon is None:
        return None
    lat, lon = latlon
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ValueError(f"take-off point {lat:g},{lon:g} is not a latitude,longitude")
    north, east = local_offset(course.origin_lat_deg, course.origin_lon_deg, lat, lon)
    if math.hypot(north, east) > 1000.0:
        raise ValueError(f"take-off point is {math.hypot(north, east):.0f} m from the course")
    return north, east


def _radio_for(url: LinkUrl, radio: RadioConfig) -> RadioConfig:
    if url.kind == "serial" and url.baud:
        return dataclasses.replace(radio, baud=url.baud)
    return radio


def _describe(setup: Setup) -> str:
    o = setup.options
    q = QUALITIES[o.gps]
    links = ", ".join(
        f"{u} ({'TARGETS' if r == 'heli' else 'TARGETS+STATUS'})" for r, u in setup.urls
    )
    speed = "max" if o.speedup is None else f"{o.speedup:g}x"
    return (
        f"deckhand sim platform: {setup.course.name} course at {o.speed_m_s:g} m/s, "
        f"{q.name} GPS (fix type {q.fix_type}), {o.baud} baud, speed-up {speed}; links: {links}"
    )


async def _main(setup: Setup, err: TextIO) -> int:
    o = setup.options
    links: list[Link] = []
    ports = []
    for i, (role, url) in enumerate(setup.urls):
        link = make_link(url, name=f"{role}{i}")
        links.append(link)
        ports.append(Port(role, link.send, _radio_for(url, setup.radio), str(url)))
    script = None
    if o.survey_dwell_s is not None:
        script = SurveyScript(o.survey_dwell_s, o.survey_start_s)
    runner = PlatformRunner(ports, setup.config, setup.course, survey_script=script)
    for start, length in o.dropouts:
        runner.sim.add_dropout(start, length)
    running = False
    try:
        for i, link in enumerate(links):
            link.on_data = runner.on_data(i)
            await link.open()
        print(_describe(setup), file=err, flush=True)
        running = True
        await runner.run(o.duration_s)
    except LinkOpenError as exc:
        print(f"deckhand sim platform: error: {exc}", file=err)
        return 1
    finally:
        for link in links:
            with contextlib.suppress(Exception):
                await link.close()
        if running:  # also after Ctrl-C
            _report(runner, err)
    return 0


def _report(runner: PlatformRunner, err: TextIO) -> None:
    t = runner.sim.time_s
    print(f"deckhand sim platform: {t:.1f} s simulated", file=err)
    for port, radio in zip(runner.ports, runner.downlinks, strict=True):
        st = radio.stats
        print(
            f"  {port.name}: {port.frames_sent} frames sent, {st.frames_lost} lost, "
            f"{st.frames_corrupted} corrupted, {st.frames_overflowed} overflowed",
            file=err,
        )


def execute(setup: Setup, err: TextIO) -> int:
    """Open the links and run; 0 when the duration ends, 1 when a link cannot be opened."""
    try:
        return clock.run(_main(setup, err), speedup=setup.options.speedup, io_grace_s=0.0)
    except KeyboardInterrupt:
        return 130
    except asyncio.CancelledError:
        return 130
