"""The whole system in one process: both simulators, the station, the pilot and the recorder.

``DemoSystem(options)`` builds everything on the running loop: a Station with a platform link
and a vehicle link, each listening on a free loopback UDP port; the simulated platform on its
course, talking to the platform link through its radio model; the simulated helicopter (home
at the platform's take-off point) talking MAVLink to the vehicle link; the pilot flying the
cargo mission; the recorder writing the session. The faults the tests need (the platform link
cut, a spoofed TARGETS frame, the platform's GPS degraded, the helicopter's transmitter
silenced, other MAVLink senders on the helicopter's radio) are methods, so a test or a
scripted run can call them at any moment. No Textual here (the console is added by
``gcs.commands.demo``).

``backend="mavsdk"`` flies the px4 flavour through MAVSDK instead of the station's vehicle
link (the simulated helicopter then talks to MAVSDK on its own loopback port; MAVSDK keeps real
time, so run such a demo on the real or a modestly scaled clock, not the virtual one);
``control="follow"`` flies the legs in the autopilot's own follow mode fed FOLLOW_TARGET.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
from dataclasses import dataclass, replace
from typing import Any

from bridge.backends.base import VehicleBackend
from bridge.guidance.prediction import LinkTiming
from bridge.guidance.targeting import GuidanceConfig
from bridge.links import Link, make_link, parse_link_url
from bridge.mission import MissionConfig
from bridge.mission.config import Control, FailsafeAction
from bridge.pilot import Pilot, PilotConfig
from bridge.station import LinkSpec, Station
from gcs.demo_tracking import TruthTracker
from gcs.handover import Flight
from gcs.survey.service import SurveyService
from protocol import Survey, Targets, encode
from sim_vehicle.heli.runner import HeliRunner
from sim_vehicle.heli.vehicle import SimVehicle
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.radio import RadioConfig

DEMO_SURVEY_ID = 1
PLATFORM_BAUD = 57_600
DESCEND_M_S = 1.0
ALIGN_DWELL_S = 0.5


@dataclass(frozen=True, slots=True)
class DemoOptions:
    """What a demo run is made of."""

    flavor: str = "ardupilot"
    seed: int = 0
    course: str = "line"
    speed_m_s: float = 2.0
    gps: str = "rtk"
    compensate: bool = True
    missing_action: FailsafeAction = "hold"
    runup_s: float | None = None  # None: the mission's default for the flavour
    heli_params: tuple[tuple[str, float], ...] = ()
    silence_s: float | None = 2.0
    backend: str = "pymavlink"  # or "mavsdk" (px4 only)
    control: Control = "setpoints"  # or "follow": the autopilot's follow mode
    follow_beacon: bool = False
    vehicle_sysid: int | None = None  # pin this system (else the first autopilot heard)


class DemoSystem:
    """Builds, runs and takes apart the simulated system around one station."""

    def __init__(self, options: DemoOptions) -> None:
        self.options = options
        self.backend = make_backend(options)
        links = [LinkSpec("platform", "udp:127.0.0.1:0", "platform")]
        if self.backend is None:
            links.append(LinkSpec("vehicle", "udp:127.0.0.1:0", "vehicle"))
        self.station = Station(
            links, silence_s=options.silence_s, vehicle_system=options.vehicle_sysid
        )
        self.mavsdk_port = 0
        pconf = PlatformConfig(speed_m_s=options.speed_m_s, gps=options.gps, seed=options.seed)
        self.platform_cfg = pconf
        self.platform_cut = False
        self._platform_link: Link | None = None
        self.platform = PlatformRunner(
            [Port("gs", self._to_station, RadioConfig(baud=PLATFORM_BAUD), "platform radio")],
            pconf,
            build_course(options.course),
        )
        sim = self.platform.sim
        lat, lon = sim.latlon(*sim.takeoff_ne_m)
        params = {"SIM_SEED": float(options.seed), **dict(options.heli_params)}
        self.vehicle = SimVehicle(
            options.flavor, (lat, lon, pconf.geometry.ground_alt_m), deck=sim, params=params
        )
        self.heli = HeliRunner(self.vehicle)
        self.survey = Survey(DEMO_SURVEY_ID, tuple(pconf.geometry.survey_offsets()))
        pilot_cfg = PilotConfig(follow_beacon=options.follow_beacon)
        self.pilot = Pilot(
            self.station, self.mission_config(), self.survey, pilot_cfg, self.backend
        )
        self.tracker = TruthTracker(self.pilot, sim, self.vehicle)
        # The survey service keeps the pilot's survey on the platform (its database, if any,
        # is the run's: ``run_demo`` sets ``engine``).
        flight = Flight(self.station, self.pilot)
        self.surveys = SurveyService(self.station, None, "platform", flight, pilot=self.pilot)
        self._tasks: list[asyncio.Task[Any]] = []

    def mission_config(self) -> MissionConfig:
        """The mission as an operator would set it up for this platform and helicopter."""
        o, geo = self.options, self.platform_cfg.geometry
        timing = LinkTiming(
            platform_baud=PLATFORM_BAUD, fix_latency_s=self.platform_cfg.gps_latency_s
        )
        guidance = GuidanceConfig(
            timing=timing, compensate=o.compensate, hook_length_m=self.vehicle.params["SIM_HOOK_M"]
        )
        cfg = MissionConfig(
            flavor="px4" if o.flavor == "px4" else "ardupilot",
            control=o.control,
            guidance=guidance,
            antenna_above_deck_m=geo.antenna_height_m - geo.deck_height_m,
            missing_action=o.missing_action,
            # The default course's straights last 15 s: descend briskly enough to grab on one.
            descend_speed_m_s=DESCEND_M_S,
            align_dwell_s=ALIGN_DWELL_S,
        )
        if o.runup_s is not None:
            cfg = replace(cfg, runup_s=o.runup_s)
        return cfg

    # --- life cycle -----------------------------------------------------------------------

    async def start(self) -> None:
        """Open the station and both simulators' links; start everything stepping."""
        await self.station.start()
        self.surveys.start()
        loop = asyncio.get_running_loop()
        ports = {name: self._port(name) for name in self.station.links}
        link = make_link(
            parse_link_url(f"udpout:127.0.0.1:{ports['platform']}"), name="sim-platform"
        )
        link.on_data = self.platform.on_data(0)
        await link.open()
        self._platform_link = link
        self.vehicle.boot_s = loop.time()
        if self.backend is None:
            await self.heli.open([f"udpout:127.0.0.1:{ports['vehicle']}"])
        else:
            self.mavsdk_port = free_udp_port()
            await self.heli.open([f"udpout:127.0.0.1:{self.mavsdk_port}"])
        self._tasks = [
            loop.create_task(self.platform.run(), name="sim-platform"),
            loop.create_task(self.heli.run(), name="sim-heli"),
        ]
        if self.backend is not None:  # the helicopter must be running to be found
            await self.backend.connect(f"udpin://127.0.0.1:{self.mavsdk_port}")
        self._tasks += [
            loop.create_task(self.pilot.run(), name="pilot"),
            loop.create_task(self.tracker.run(), name="tracker"),
        ]

    def _port(self, name: str) -> int:
        addr = self.station.links[name].local_address
        if addr is None:
            raise RuntimeError(f"link {name} has no local address")
        return addr[1]

    async def stop(self) -> None:
        """Stop everything this system started (the station last)."""
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        self._tasks = []
        await self.surveys.stop()
        if self.backend is not None:
            await self.backend.close()
        await self.heli.close()
        if self._platform_link is not None:
            await self._platform_link.close()
        await self.station.stop()

    def failed_task(self) -> BaseException | None:
        """The exception of a component that ended on its own, if any."""
        for task in self._tasks:
            if task.done() and not task.cancelled() and task.exception() is not None:
                return task.exception()
        return None

    # --- the platform's side of its link --------------------------------------------------

    def _to_station(self, data: bytes) -> None:
        if not self.platform_cut and self._platform_link is not None:
            self._platform_link.send(data)

    def cut_platform_link(self, cut: bool = True) -> None:
        """Lose (True) or restore (False) everything the platform sends to the station."""
        self.platform_cut = cut

    def spoof_targets(self, north_m: float = 200.0, seq: int = 0) -> None:
        """Send a well-formed TARGETS frame whose points sit ``north_m`` from the true ones."""
        sim = self.platform.sim
        dlat = north_m / 111_320.0
        points = tuple((lat + dlat, lon) for lat, lon in sim.point_positions())
        vn, ve = sim.velocity_ne()
        hdg = (sim.true_heading_deg() + 180.0) % 360.0 - 180.0
        if self._platform_link is not None:
            self._platform_link.send(encode(Targets(points, vn, ve, hdg), seq))

    # --- the helicopter's side of its link -------------------------------------------------

    def mute_vehicle(self, mute: bool = True) -> None:
        """Silence (True) or restore (False) everything the helicopter sends to the station."""
        self.heli.muted = mute

    def inject_vehicle_link(self, data: bytes) -> None:
        """Send MAVLink bytes to the station from the helicopter's own socket: another sender
        on the same radio, indistinguishable by address."""
        for link in self.heli.links:
            link.send(data)

    def set_platform_gps(self, quality: str) -> None:
        """Change the platform's GPS fix quality (rtk, float, dgps, gps) from now on."""
        self.platform.sim.set_gps_quality(quality)

    @property
    def platform_frames_sent(self) -> int:
        return self.platform.downlinks[0].stats.frames_in


def make_backend(options: DemoOptions) -> VehicleBackend | None:
    """The MAVSDK backend for ``backend="mavsdk"`` (px4 only), None for the pymavlink path."""
    if options.backend == "pymavlink":
        return None
    if options.backend != "mavsdk":
        raise ValueError(f"backend must be pymavlink or mavsdk, got {options.backend!r}")
    if options.flavor != "px4" or options.control != "setpoints":
        raise ValueError("the MAVSDK backend flies the px4 flavour with offboard set-points")
    from bridge.backends.mavsdk_backend import MavsdkBackend

    return MavsdkBackend()


def free_udp_port() -> int:
    """A loopback UDP port free at this moment."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
