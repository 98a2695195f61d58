"""The whole system in one process: both simulators and the station runtime on their links.

``DemoSystem(options, engine)`` builds the production runtime (``gcs.runtime.core``: the
station, the pilot flying the cargo mission, the recording when ``engine`` is given) on a
platform link and a vehicle link, each listening on a free loopback UDP port, and the
simulators that lead to them: the simulated platform on its course (``course``, ``speed_m_s``,
``gps``), talking to the platform link through its radio model (``radio``: loss, bit errors,
latency, jitter and bursts that the mission's configuration does not know of, only the baud);
the simulated helicopter (home at the platform's take-off point) talking MAVLink to the
vehicle link. The truth tracker is layered on the runtime's
pilot. The faults the tests need (the platform link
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
import socket
from dataclasses import dataclass, field, replace

from sqlalchemy import Engine

from bridge.backends.base import VehicleBackend
from bridge.config import RecorderConfig, StationConfig
from bridge.guidance.targeting import GuidanceConfig
from bridge.guidance.track import LinkTiming
from bridge.links import Link, make_link, parse_link_url
from bridge.mission import MissionConfig
from bridge.mission.config import Control, FailsafeAction
from bridge.pilot.config import PilotConfig
from bridge.pilot.pilot import Pilot
from bridge.rig import PLATFORM_BAUD
from bridge.router.endpoint import OutConfig, endpoints_of
from bridge.station.link_spec import LinkSpec
from bridge.station.station import Station
from gcs.demo.tracking import TruthTracker
from gcs.runtime.core import (
    PilotSettings,
    RecordingSettings,
    Runtime,
    RuntimeConfig,
    build_runtime,
)
from gcs.runtime.recording import MissionRecording
from protocol import Survey, Targets, encode
from sim_vehicle.heli.runner import HeliRunner
from sim_vehicle.heli.vehicle import SimVehicle
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.radio import RadioConfig

DEMO_SURVEY_ID = 1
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
    #: Other ground stations on the vehicle link (``--out`` URLs: ``bridge.router``).
    out: tuple[str, ...] = ()
    #: The platform's own MAVLink system id (its beacon; None: none), and whether the beacon
    #: goes to the helicopter too (``--platform-sysid``, ``--beacon-to-vehicle``).
    platform_sysid: int | None = 17
    beacon_to_vehicle: bool = False
    #: The platform link's radio. Only its baud is in the mission's configuration: its
    #: latency, jitter and bursts are unknown to the bridge, as a real link's are.
    radio: RadioConfig = field(default_factory=lambda: RadioConfig(baud=PLATFORM_BAUD))


class DemoSystem:
    """Builds, runs and takes apart the simulated system around one station runtime."""

    def __init__(self, options: DemoOptions, engine: Engine | None = None) -> None:
        self.options = options
        check_backend(options)
        self.mavsdk_port = free_udp_port() if options.backend == "mavsdk" else 0
        pconf = PlatformConfig(speed_m_s=options.speed_m_s, gps=options.gps, seed=options.seed)
        self.platform_cfg = pconf
        self.platform_cut = False
        self._platform_link: Link | None = None
        self.platform = PlatformRunner(
            [Port("gs", self._to_station, options.radio, "platform radio")],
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
        self.runtime: Runtime = build_runtime(self.runtime_config(engine is not None), engine)
        self.tracker = TruthTracker(self.pilot, sim, self.vehicle)

    def runtime_config(self, recorded: bool = True) -> RuntimeConfig:
        """The production runtime with its links pointed at the simulators."""
        o = self.options
        vehicle_url = "udp:127.0.0.1:0"
        if o.backend == "mavsdk":  # MAVSDK listens where the simulated helicopter sends
            vehicle_url = f"udp:127.0.0.1:{self.mavsdk_port}"
        links = (
            LinkSpec("platform", "udp:127.0.0.1:0", "platform"),
            LinkSpec("vehicle", vehicle_url, "vehicle"),
        )
        recording = RecordingSettings("demo", RecorderConfig(commit_interval_s=0.2))
        pilot = PilotSettings(
            self.mission_config(),
            PilotConfig(follow_beacon=o.follow_beacon),
            "mavsdk" if o.backend == "mavsdk" else "pymavlink",
            self.survey,
        )
        return RuntimeConfig(
            links=links,
            station=StationConfig(silence_s=o.silence_s or 2.0, vehicle_sysid=o.vehicle_sysid),
            station_silence=o.silence_s is not None,
            recording=recording if recorded else None,
            pilot=pilot,
            endpoints=endpoints_of(tuple(OutConfig(url) for url in o.out)),
            platform_sysid=o.platform_sysid,
            beacon_to_vehicle=o.beacon_to_vehicle,
        )

    @property
    def station(self) -> Station:
        return self.runtime.station

    @property
    def pilot(self) -> Pilot:
        pilot = self.runtime.pilot
        assert pilot is not None  # the demo's runtime always has one
        return pilot

    @property
    def backend(self) -> VehicleBackend | None:
        return self.runtime.backend

    @property
    def recording(self) -> MissionRecording | None:
        return self.runtime.recording

    def mission_config(self) -> MissionConfig:
        """The mission as an operator would set it up for this platform and helicopter."""
        o, geo = self.options, self.platform_cfg.geometry
        timing = LinkTiming(
            platform_baud=o.radio.baud, fix_latency_s=self.platform_cfg.gps_latency_s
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
        """Start the runtime and both simulators on its links; start everything stepping."""
        rt = self.runtime
        loop = asyncio.get_running_loop()
        self.vehicle.boot_s = loop.time()
        if self.options.backend == "mavsdk":  # the helicopter must be running to be found
            await self.heli.open([f"udpout:127.0.0.1:{self.mavsdk_port}"])
            rt.spawn(self.heli.run(), "sim-heli")
        await rt.start()
        link = make_link(
            parse_link_url(f"udpout:127.0.0.1:{self._port('platform')}"), name="sim-platform"
        )
        link.on_data = self.platform.on_data(0)
        await link.open()
        self._platform_link = link
        rt.spawn(self.platform.run(), "sim-platform")
        if self.options.backend != "mavsdk":
            await self.heli.open([f"udpout:127.0.0.1:{self._port('vehicle')}"])
            rt.spawn(self.heli.run(), "sim-heli")
        rt.start_pilot()
        rt.spawn(self.tracker.run(), "tracker")

    def _port(self, name: str) -> int:
        addr = self.station.links[name].local_address
        if addr is None:
            raise RuntimeError(f"link {name} has no local address")
        return addr[1]

    async def stop(self) -> None:
        """Stop everything this system started: the tasks, the simulators, the runtime."""
        await self.runtime.stop_tasks()
        await self.heli.close()
        if self._platform_link is not None:
            await self._platform_link.close()
        await self.runtime.aclose()

    def failed_task(self) -> BaseException | None:
        """The exception of a component that ended on its own, if any."""
        return self.runtime.failed_task()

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


def check_backend(options: DemoOptions) -> None:
    """``backend="mavsdk"`` flies the px4 flavour with offboard set-points only."""
    if options.backend == "pymavlink":
        return
    if options.backend != "mavsdk":
        raise ValueError(f"backend must be pymavlink or mavsdk, got {options.backend!r}")
    if options.flavor != "px4" or options.control != "setpoints":
        raise ValueError("the MAVSDK backend flies the px4 flavour with offboard set-points")


def free_udp_port() -> int:
    """A loopback UDP port free at this moment."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
