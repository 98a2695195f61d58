"""What the console shows, as plain values: no Textual here, so tests and benchmarks can build them.

The console's state keeper turns station events into these; widgets only render them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

LatLon = tuple[float, float]


@dataclass(frozen=True, slots=True)
class LinkView:
    """One link's health, as the link panel shows it."""

    name: str
    role: str  # "platform" or "vehicle"
    url: str
    up: bool
    msgs_per_s: float
    bytes_per_s: float
    loss_pct: float
    crc_errors: int
    age_s: float | None  # None: nothing received yet
    invalid_values: int = 0  # messages refused for their values (CRC good, values not)
    #: An endpoint's (another ground station, ``bridge.router``): sent to it, and refused.
    sent_per_s: float = 0.0
    refused: int = 0


@dataclass(frozen=True, slots=True)
class PlatformView:
    """The platform as its link reports it."""

    points: tuple[LatLon, ...] = ()
    heading_deg: float = 0.0
    v_north_m_s: float = 0.0
    v_east_m_s: float = 0.0
    antenna: LatLon | None = None
    antenna_alt_m: float | None = None
    takeoff: LatLon | None = None
    fix_type: int | None = None
    satellites: int | None = None
    hdop: float | None = None
    survey_id: int | None = None
    survey_mode: bool = False
    age_s: float | None = None

    @property
    def speed_m_s(self) -> float:
        return float((self.v_north_m_s**2 + self.v_east_m_s**2) ** 0.5)


@dataclass(frozen=True, slots=True)
class HeliView:
    """The helicopter as its MAVLink link reports it."""

    connected: bool = False
    mode: str = "-"
    armed: bool = False
    position: LatLon | None = None
    rel_alt_m: float | None = None
    ground_speed_m_s: float | None = None
    heading_deg: float | None = None
    battery_pct: float | None = None
    battery_v: float | None = None
    gps_fix: int | None = None
    gps_sats: int | None = None
    setpoint: LatLon | None = None
    setpoint_alt_m: float | None = None
    heartbeat_age_s: float | None = None
    status_texts: tuple[str, ...] = ()
    track: tuple[LatLon, ...] = ()


@dataclass(frozen=True, slots=True)
class MissionView:
    """The cargo mission's progress."""

    phase: str = "idle"
    bucket: int | None = None
    carrying: bool = False
    delivered: int = 0
    total: int = 4
    attempts: int = 0
    elapsed_s: float = 0.0
    #: The active alarms, oldest first (a cleared alarm is gone).
    alarms: tuple[str, ...] = ()
    #: What the mission waits for (the pilot's snapshot).
    waiting_for: str = ""
    #: For buckets 1-4: "waiting", "carried", "delivered" or "skipped".
    buckets: tuple[str, ...] = ("waiting",) * 4
    tracking_error_m: float | None = None
    #: The platform link's latency flown with: the online estimate, or the configured value.
    latency_s: float = 0.0
    latency_estimated: bool = False


@dataclass(frozen=True, slots=True)
class ConsoleView:
    """Everything on the main screen at one moment."""

    now: float = 0.0
    links: tuple[LinkView, ...] = ()
    platform: PlatformView = field(default_factory=PlatformView)
    heli: HeliView = field(default_factory=HeliView)
    mission: MissionView = field(default_factory=MissionView)
    recording: bool = False
    db_url: str = ""
    #: The event log's latest lines (up to 200), in time order.
    events: tuple[str, ...] = ()
    events_total: int = 0
    #: Changes when a late line went in before lines already shown: the log is drawn again.
    events_reordered: int = 0
