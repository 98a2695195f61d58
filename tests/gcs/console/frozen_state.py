"""A fixed simulator state for snapshot tests and screenshots: the simulated platform stepped
as a pure object (seed 0, no sockets, no wall clock) and the views the console shows of it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from gcs.console.views import ConsoleView, HeliView, LinkView, MissionView, PlatformView
from gcs.survey.workflow import SurveyWorkflow
from protocol import Ack, Status, Targets
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.world import PlatformSim

if TYPE_CHECKING:
    from textual.pilot import Pilot

    from gcs.console.app import DeckhandConsole

VIEW_PERIOD_S = 0.2


def _links(t: float) -> tuple[LinkView, ...]:
    return (
        LinkView("platform", "platform", "udp:127.0.0.1:14600", True, 25.0, 1405.0, 0.0, 0, 0.04),
        LinkView("vehicle", "vehicle", "udp:127.0.0.1:14550", True, 48.0, 2100.0, 0.0, 0, 0.02),
    )


def _heli(targets: Targets, t: float, track: list[tuple[float, float]]) -> HeliView:
    lat, lon = targets.points[0]
    here = (lat - 0.000012, lon + 0.000008)
    track.append(here)
    return HeliView(
        connected=True, mode="GUIDED", armed=True, position=here, rel_alt_m=4.2,
        ground_speed_m_s=2.0, heading_deg=targets.heading_deg, battery_pct=87.0, battery_v=22.9,
        gps_fix=6, gps_sats=15, setpoint=(lat, lon), setpoint_alt_m=4.2,
        heartbeat_age_s=0.4, status_texts=("Rotor runup complete",), track=tuple(track[-150:]),
    )  # fmt: skip


def _platform(targets: Targets, status: Status | None, t: float) -> PlatformView:
    view = PlatformView(
        points=targets.points, heading_deg=targets.heading_deg,
        v_north_m_s=targets.v_north_m_s, v_east_m_s=targets.v_east_m_s, age_s=0.03,
    )  # fmt: skip
    if status is None:
        return view
    return PlatformView(
        **{name: getattr(view, name) for name in ("points", "heading_deg", "v_north_m_s",
                                                   "v_east_m_s", "age_s")},
        antenna=(status.antenna_lat_deg, status.antenna_lon_deg),
        antenna_alt_m=status.antenna_alt_m, takeoff=(status.takeoff_lat_deg,
                                                     status.takeoff_lon_deg),
        fix_type=status.fix_type, satellites=status.satellites, hdop=status.hdop,
        survey_id=status.survey_id, survey_mode=status.survey_mode,
    )  # fmt: skip


EVENTS = (
    "      0.0  platform up",
    "      0.0  vehicle up",
    "      2.0  mission state preflight",
    "     12.5  mission state takeoff",
    "     21.0  mission state transit: bucket 1",
)


def _view(
    t: float, targets: Targets, status: Status | None, track: list[tuple[float, float]], k: int
) -> ConsoleView:
    events = tuple(e for e in EVENTS if float(e.split()[0]) <= t)
    mission = MissionView(
        phase="transit", bucket=1, delivered=0, attempts=1, elapsed_s=t,
        tracking_error_m=0.03 + 0.02 * ((k // 50) % 3),
        buckets=("carried", "waiting", "waiting", "waiting"),
    )  # fmt: skip
    return ConsoleView(
        now=t, links=_links(t), platform=_platform(targets, status, t),
        heli=_heli(targets, t, track), mission=mission, recording=True,
        db_url="sqlite:///deckhand.db", events=events, events_total=len(events),
    )  # fmt: skip


def main_views(seconds: float = 40.0) -> list[ConsoleView]:
    """The main screen's views every 0.2 s of a platform driving its course for ``seconds``."""
    sim = PlatformSim(PlatformConfig(seed=0))
    targets: Targets | None = None
    status: Status | None = None
    views: list[ConsoleView] = []
    track: list[tuple[float, float]] = []
    next_view, k = 0.0, 0
    while k * sim.dt_s < seconds:
        t = k * sim.dt_s
        for frame in sim.step(t):
            if isinstance(frame.message, Targets):
                targets = frame.message
            elif isinstance(frame.message, Status):
                status = frame.message
        if targets is not None and t >= next_view:
            next_view = t + VIEW_PERIOD_S
            views.append(_view(t, targets, status, track, k))
        k += 1
    return views


@dataclass(slots=True)
class FrozenSurvey:
    """A survey backend on a pure, stepped platform: a fixed ``now``, nothing sent."""

    workflow: SurveyWorkflow
    time_s: float = 0.0
    saved: list[str] = field(default_factory=list)

    def now(self) -> float:
        return self.time_s

    def save(self) -> str:
        return "survey 2 saved as version 1"

    def pump(self) -> None:
        return None

    def refusal(self) -> str | None:
        return None


def surveyed(marks: int = 9) -> FrozenSurvey:
    """The survey workflow after ``marks`` marks (9: the reference and all eight points)."""
    sim = PlatformSim(PlatformConfig(seed=0))
    wf = SurveyWorkflow(2, 10.0, place_antenna=sim.set_antenna_on)
    sim.set_motion(False)
    k, done = 0, 0
    while done < marks or wf.current is not None:
        t = k * sim.dt_s
        for frame in sim.step(t):
            msg = frame.message
            if isinstance(msg, Targets):
                wf.on_targets(msg, t)
            elif isinstance(msg, Status):
                wf.on_status(msg, t)
            elif isinstance(msg, Ack):
                wf.on_ack(msg, t)
        if wf.step == "still" and wf.platform_still():
            wf.confirm_still()
        elif wf.current is None and wf.target is not None and done < marks and wf.start_mark(t):
            done += 1
        k += 1
    return FrozenSurvey(wf, k * sim.dt_s)


class FrozenBackend:
    """A console backend that plays a list of views and then keeps showing the last one."""

    def __init__(self, views: list[ConsoleView], survey: FrozenSurvey | None = None) -> None:
        self.views = views
        self.i = 0
        self.survey = survey

    def view(self) -> ConsoleView:
        v = self.views[min(self.i, len(self.views) - 1)]
        self.i += 1
        return v

    @property
    def exhausted(self) -> bool:
        return self.i >= len(self.views)

    def act(self, action: str) -> str:
        return f"{action}: not in a snapshot"


#: A finished mission's report (the demo's keys; made-up figures of a plausible run).
REPORT: dict[str, Any] = {
    "buckets_delivered": 4, "grab_attempts": 5, "place_attempts": 4, "realigns": 2,
    "mission_time_s": 318.4,
    "tracking_error_m": {"rms": 0.0412, "p95": 0.0851, "max": 0.1633},
    "latency_estimate_s": 0.0412,
    "platform_link": {"sent": 3184, "received": 3180, "crc_errors": 0, "seq_gaps": 4,
                      "invalid_values": 0},
    "db": "sqlite:///deckhand.db", "tracking_error_low_m": {"rms": 0.021, "p95": 0.04, "max": 0.07},
    "phase": "done", "ended": "finished", "complete": True,
    "buckets": {"1": "delivered", "2": "delivered", "3": "delivered", "4": "delivered"},
    "skipped": [], "dropped": [], "alarms": 1, "alarm_episodes_by_name": {"targets stale": 1},
    "alarms_active": [],
}  # fmt: skip


def finished(backend: FrozenBackend) -> FrozenBackend:
    """The backend with the mission ended: ``REPORT`` as its summary, a short event log."""
    backend.summary = lambda: REPORT  # type: ignore[attr-defined]
    backend.log_lines = [  # type: ignore[attr-defined]
        f"{t:8.1f}  mission state {p}"
        for t, p in enumerate(("preflight", "takeoff", "transit", "align", "descend", "grab"))
    ]
    return backend


async def played(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    """Every frozen view drawn (the app's own timer may draw some too)."""
    backend = app.backend
    assert isinstance(backend, FrozenBackend)
    await pilot.pause()
    while not backend.exhausted:
        app.tick()
    app.tick()
    await pilot.pause()


async def settled(app: DeckhandConsole, pilot: Pilot[Any]) -> None:
    """Draw again once the new screen is laid out (its drawing depends on its size)."""
    for _ in range(3):
        await pilot.pause()
        app.tick()
    await pilot.pause()
