"""One interpretation: the mission hears what the vehicle state reports.

A real simulated helicopter session (sim_vehicle.heli flown by the mission through the MAVLink
adapters, on plain ``now`` floats) is recorded as the bytes the helicopter sent. Replayed through
a ``VehicleState``, every message's mission events are the mapping of the part the state took,
equal to what the mission heard in the run, and agree field by field with the state; replayed
through a ``Station``, each ``VehicleMessage.update`` is that same part.
"""

from __future__ import annotations

from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sim_loop import SimRun

from bridge.mission import Phase
from bridge.mission.events import (
    CommandAck,
    Event,
    GpsTime,
    VehicleEkf,
    VehicleGps,
    VehicleHeartbeat,
    VehicleParam,
    VehiclePosition,
    VehiclePrearm,
    VehicleText,
)
from bridge.mission.vehicle_events import ACKED, events_from_mavlink, mission_events
from bridge.modes import AUTOPILOTS, MISSION_MODES, mode_number
from bridge.param_wire import from_wire
from bridge.station.station import LinkSpec, Station, VehicleMessage
from bridge.station.vehicle_state import VehicleState, VehicleUpdate

Recording = list[tuple[float, bytes]]


class RecordedRun(SimRun):
    """A SimRun that keeps every chunk the helicopter sent, with its time."""

    def __post_init__(self) -> None:
        super().__post_init__()
        self.recording: Recording = []
        self.heard: list[Event] = []

    def _vehicle_events(self, data: bytes) -> list[Event]:
        if data:
            self.recording.append((self.now, data))
        events = super()._vehicle_events(data)
        self.heard += events
        return events


_RUNS: dict[str, RecordedRun] = {}


def session(flavor: str) -> RecordedRun:
    """Start to the first transit leg: streams, arming, run-up, take-off, mode changes, ACKs."""
    if flavor not in _RUNS:
        run = RecordedRun(flavor=flavor)
        run.start()
        run.run_until(Phase.TRANSIT, max_s=120)
        assert run.mission.phase is Phase.TRANSIT, run.records[-5:]
        _RUNS[flavor] = run
    return _RUNS[flavor]


def messages(recording: Recording) -> list[tuple[float, Any]]:
    parser = mavlink.MAVLink(None)
    return [(t, m) for t, data in recording for m in parser.parse_buffer(data) or []]


def agrees(event: Event, state: VehicleState, flavor: str) -> None:
    """``event`` says what ``state`` holds now."""
    match event:
        case VehicleHeartbeat():
            hb = state.heartbeat
            assert hb is not None and event.armed == hb.armed
            autopilot = AUTOPILOTS[flavor]
            # two spellings (the mission's AUTO.LOITER, mavutil's LOITER), one mode
            assert mode_number(autopilot, event.mode) == hb.custom_mode
            assert mode_number(autopilot, hb.mode) == hb.custom_mode
        case VehiclePosition():
            p = state.position
            assert p is not None
            assert (event.lat_deg, event.lon_deg, event.alt_m) == (
                p.lat_deg, p.lon_deg, p.alt_msl_m,
            )  # fmt: skip
            assert (event.v_north_m_s, event.v_east_m_s, event.v_down_m_s) == (
                p.v_north_m_s, p.v_east_m_s, p.v_down_m_s,
            )  # fmt: skip
        case VehicleGps():
            assert state.gps is not None and event.fix_type == state.gps.fix_type
            assert event.satellites == (state.gps.satellites or 0)
        case VehicleEkf():
            assert state.estimator is not None and event.ready == state.estimator.ready
        case VehicleText():
            last = state.status_texts[-1]
            assert (event.text, event.severity) == (last.text, last.severity)
        case VehiclePrearm():
            assert state.battery is not None and event.ok == state.battery.prearm_ok
        case VehicleParam():
            # PX4 sends an integer's bytes as the float (bridge.param_wire): decoded once, here
            raw = state.params[event.name]
            assert event.value == from_wire(raw.value, raw.param_type, flavor)
        case CommandAck():
            ack = state.acks[-1]
            assert event.command == ACKED[ack.command] and event.accepted == ack.accepted
        case GpsTime():  # SYSTEM_TIME: not kept in the state, only passed on
            assert event.gps_s > 0.0
        case _:
            pytest.fail(f"not a vehicle event: {event!r}")


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_mission_events_are_the_vehicle_state_s_reading(flavor: str) -> None:
    run = session(flavor)
    state = VehicleState()
    replayed: list[Event] = []
    for t, msg in messages(run.recording):
        part = state.update(msg, t)
        events = mission_events(part, flavor)
        assert events == events_from_mavlink(msg, flavor, now=t)
        for event in events:
            agrees(event, state, flavor)
        replayed += events
    assert replayed == run.heard  # exactly what the mission heard in the run
    kinds = {type(e) for e in replayed}
    heard = {VehicleHeartbeat, VehiclePosition, VehicleGps, VehicleText, CommandAck, VehiclePrearm}
    heard |= {GpsTime, VehicleParam}  # ArduPilot's H_RSC_RUNUP_TIME, PX4's failsafes
    assert kinds == heard | ({VehicleEkf} if flavor == "ardupilot" else set())
    modes = {e.mode for e in replayed if isinstance(e, VehicleHeartbeat) and e.armed}
    assert MISSION_MODES[flavor]["guided"] in modes
    assert state.heartbeat is not None and state.heartbeat.armed


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_the_station_publishes_the_vehicle_state_s_reading(flavor: str) -> None:
    recording = session(flavor).recording
    station = Station([LinkSpec("heli", "udp:127.0.0.1:0", "vehicle")], silence_s=None)
    sub = station.subscribe("t", maxsize=1_000_000, kinds=[VehicleMessage])
    state = VehicleState()
    for t, data in recording:
        station.feed("heli", data, t)
    published = sub.drain()
    assert len(published) == len(messages(recording))
    for event, (t, msg) in zip(published, messages(recording), strict=True):
        assert isinstance(event, VehicleMessage) and event.trusted
        part: VehicleUpdate | None = state.update(msg, t)
        assert event.update == part
    assert station.vehicle().snapshot(0.0) == state.snapshot(0.0)
