"""The simulated helicopter as a MAVLink 2 vehicle, sans-IO: bytes in, bytes out, ``now`` given.

``feed(data, now)`` parses what a ground station sent and returns the answers;
``tick(now)`` returns what is due (HEARTBEAT at 1 Hz, the streams, STATUSTEXT) and runs the
failsafes; ``step(now, dt)`` advances the physics and the autopilot by one fixed step. The
``flavor`` (``ardupilot`` or ``px4``) chooses the autopilot whose rules it follows.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.pilot.mavlink_side import pack_next
from bridge.signing_check import VerifyingMAVLink
from sim_vehicle.deck import Deck
from sim_vehicle.heli import follow, mavlink_commands, mavlink_services, mavlink_setpoints, modes
from sim_vehicle.heli.airframe import Airframe
from sim_vehicle.heli.cargo import Cargo, Hook
from sim_vehicle.heli.cli_args import DEFAULT_HOME
from sim_vehicle.heli.dynamics import HeliDynamics, Wind
from sim_vehicle.heli.failsafes import Failsafes
from sim_vehicle.heli.flight import Flight
from sim_vehicle.heli.mavlink_messages import BUILDERS
from sim_vehicle.heli.mavlink_streams import Streams
from sim_vehicle.heli.modes import ModeTable
from sim_vehicle.heli.params import Params

M = mavlink
BATTERY_MAH = 16000.0
HOVER_AMPS = 40.0
STATUSTEXT_CHARS = 50
#: PX4's pre-arm failure while its estimator settles (PX4 SITL, the first seconds after boot)
PX4_NOT_READY = "Preflight Fail: heading estimate not stable"


#: PX4 modes a disarm does not come back to (they prevent arming, or take off).
PX4_NOT_AFTER_DISARM = frozenset({"AUTO.LAND", "AUTO.RTL", "AUTO.FOLLOW_TARGET", "AUTO.TAKEOFF"})


class SimVehicle:
    """One simulated helicopter behind one MAVLink system id (component 1, the autopilot)."""

    def __init__(
        self,
        flavor: str = "ardupilot",
        home: tuple[float, float, float] = DEFAULT_HOME,
        deck: Deck | None = None,
        params: dict[str, float] | None = None,
        signing_key: bytes | None = None,
        signing_timestamp: int = 0,
        boot_s: float = 0.0,
    ) -> None:
        self.flavor = flavor
        self.params = Params(flavor, params)
        self.home = home
        self.boot_s = boot_s
        p = self.params
        wind = Wind(p["SIM_WIND_SPD"], p["SIM_WIND_DIR"], p["SIM_WIND_TURB"],
                    seed=int(p["SIM_SEED"]))  # fmt: skip
        self.flight = Flight(p, HeliDynamics(Airframe(mass_kg=p["SIM_MASS_KG"]), wind), flavor)
        self.modes = ModeTable(flavor)
        self.mode_name = "STABILIZE" if flavor == "ardupilot" else "POSCTL"
        self.custom_mode = self.modes.number(self.mode_name)
        #: PX4: the mode it shows again once disarmed (UserModeIntention's
        #: _nav_state_after_disarming): the last one asked for that is not a take-off, a landing,
        #: a return or follow-me, and never a failsafe's.
        self.mode_after_disarm = self.mode_name
        self._was_armed = False
        self.streams = Streams(flavor)
        self.failsafes = Failsafes(self)
        self.failsafe = ""
        self.cargo = Cargo(deck, home) if deck is not None else None
        # Verifies a signature before its timestamp counts (pymavlink's own check does not).
        self.mav = VerifyingMAVLink(None, int(p["SYSID_THISMAV"]), M.MAV_COMP_ID_AUTOPILOT1)
        self.mav.robust_parsing = True
        if signing_key is not None:
            self._setup_signing(signing_key, signing_timestamp)
        self._outbox: list[Any] = []
        # messages refused for their signature or lack of one (of those, self.mav.wrong_key
        # were signed with another key and self.mav.replayed were replays)
        self.rejected = 0
        self.errors = 0  # messages whose fields could not be used
        self.statustexts: list[str] = []
        self._text_id = 0  # the id of the last STATUSTEXT sent in chunks
        self.last_gcs_heartbeat: float | None = None
        self.armed_time_s = 0.0
        self.follow_clock = mavlink_setpoints.StampClock()
        self.beacon_clock = mavlink_setpoints.StampClock()
        self.lead_filter = follow.LeadFilter()
        self._handlers: dict[str, Callable[[Any, float], list[Any]]] = self._handler_table()

    def _setup_signing(self, key: bytes, timestamp: int) -> None:
        s = self.mav.signing
        s.secret_key = key
        s.sign_outgoing = True
        s.link_id = 0
        s.timestamp = timestamp
        s.allow_unsigned_callback = lambda _mav, _msg_id: False

    # --- sans-IO entry points -------------------------------------------------------------

    def feed(self, data: bytes, now: float) -> bytes:
        """Parse received bytes; return the immediate answers as bytes."""
        msgs = self.mav.parse_buffer(data) or []
        out: list[Any] = []
        for msg in msgs:
            kind = msg.get_type()
            if kind == "BAD_DATA":
                if "signature" in str(getattr(msg, "reason", "")).lower():
                    self.rejected += 1
                continue
            if msg.get_srcSystem() == self.mav.srcSystem:
                continue
            handler = self._handlers.get(kind)
            if handler is None:
                continue
            try:
                out.extend(handler(msg, now))
            except (ValueError, TypeError, OverflowError, KeyError, IndexError) as exc:
                self.errors += 1
                self.say(f"{kind} refused: {exc}"[:50], M.MAV_SEVERITY_WARNING)
        return self._pack(out)

    def tick(self, now: float) -> bytes:
        """What is due now: heartbeat, streams, failsafe actions, queued STATUSTEXTs."""
        self.failsafes.check(now)
        self._drain_flight_events()
        self._px4_disarmed()
        out = [BUILDERS[m](self, now) for m in self.streams.due(now)]
        return self._pack(out)

    def step(self, now: float, dt: float) -> None:
        """One physics and control step of ``dt`` seconds ending at ``now``."""
        f = self.flight
        if f.armed:
            self.armed_time_s += dt
        if self.cargo is not None:
            f.dyn.payload_kg = self.params["SIM_BUCKET_KG"] if self.cargo.carried else 0.0
        f.step(now, dt)

    def _pack(self, msgs: list[Any]) -> bytes:
        msgs = self._outbox + msgs
        self._outbox = []
        return b"".join(pack_next(m, self.mav) for m in msgs)

    # --- state shared with the message builders and command handlers ------------------------

    def say(self, text: str, severity: int = M.MAV_SEVERITY_INFO) -> None:
        """Queue a STATUSTEXT (sent with the next answer or tick); a text longer than the
        field's 50 characters goes in chunks with one ``id`` and counted ``chunk_seq``, as
        MAVLink 2 (and PX4: "Arming denied: Resolve system health failures firs" + "t") send it."""
        self.statustexts.append(text)
        raw = text.encode("ascii", "replace")
        chunks = [raw[i : i + STATUSTEXT_CHARS] for i in range(0, len(raw), STATUSTEXT_CHARS)]
        self._text_id = self._text_id % 0xFFFF + 1 if len(chunks) > 1 else self._text_id
        for seq, chunk in enumerate(chunks or [b""]):
            text_id = self._text_id if len(chunks) > 1 else 0
            self._outbox.append(self.mav.statustext_encode(severity, chunk, text_id, seq))

    def _drain_flight_events(self) -> None:
        f = self.flight
        for text in f.events:
            self.say(text)
        f.events.clear()
        for behaviour in f.requests:
            self.set_mode(self.modes.name_for(behaviour), now=None)
        f.requests.clear()

    def gps_ready(self, now: float) -> bool:
        return now - self.boot_s >= self.params["SIM_GPS_DELAY"]

    def prearm_failure(self, now: float) -> str | None:
        """Why the helicopter may not arm now, or None (ardupilot wording; px4 its own)."""
        if self.flavor == "ardupilot":
            if self.interlock_engaged(now):  # ArduPilot checks nothing else while engaged
                return "PreArm: Motor Interlock Enabled"
            if not self.gps_ready(now):
                return "PreArm: GPS and EKF not ready (need 3D fix)"
            if self._settling(now):
                return "PreArm: Accels inconsistent"
            if self.flight.behaviour in (modes.RTL, modes.LAND, modes.FOLLOW):
                return "PreArm: Mode not armable"
            return None
        if not self.gps_ready(now):
            return PX4_NOT_READY
        if self.flight.behaviour in (modes.RTL, modes.LAND):
            return "Arming denied: mode not armable"
        return None

    def _settling(self, now: float) -> bool:
        """Within SIM_ARM_SETTLE of the first pre-arm check with the interlock low (a check
        asked for now, as at an arming command, is a first one too)."""
        if self.failsafes.checks_from is None:
            self.failsafes.checks_from = now
        return now - self.failsafes.checks_from < self.params["SIM_ARM_SETTLE"]

    def arm_failure(self, now: float) -> str | None:
        """Why an arming command is refused now: the pre-arm failure, worded as ArduPilot does
        when it checks at the command ("Arm: Accels inconsistent")."""
        reason = self.prearm_failure(now)
        if self.flavor == "ardupilot" and reason == "PreArm: Accels inconsistent":
            return "Arm: Accels inconsistent"
        return reason

    def interlock_engaged(self, now: float) -> bool:
        return self.failsafes.interlock(now)

    def battery(self, now: float) -> tuple[float, float, int]:
        """(volts, amps, percent remaining) of a 6S pack drawn down by flight time."""
        used = self.consumed_mah(now) / BATTERY_MAH
        amps = HOVER_AMPS * self.flight.dyn.collective / 0.5 if self.flight.armed else 0.5
        return 25.2 - 4.2 * used, amps, max(0, round(100 * (1.0 - used)))

    def consumed_mah(self, now: float) -> float:
        return self.armed_time_s * HOVER_AMPS / 3.6

    def hook(self) -> Hook:
        d = self.flight.dyn
        return Hook(d.n, d.e, d.u - self.params["SIM_HOOK_M"], d.vn, d.ve)

    def _px4_disarmed(self) -> None:
        """PX4, just disarmed: back in the mode asked before the landing (measured on PX4 SITL:
        OFFBOARD again after a failsafe's or a NAV_LAND's AUTO.LAND)."""
        armed, was = self.flight.armed, self._was_armed
        self._was_armed = armed
        if self.flavor == "px4" and was and not armed and self.mode_name != self.mode_after_disarm:
            self.set_mode(self.mode_after_disarm, now=None, failsafe=True)

    def set_mode(self, name: str, now: float | None, failsafe: bool = False) -> str | None:
        """Enter a mode by name; returns the refusal reason, or None when entered. A failsafe's
        mode (``failsafe``) is not one PX4 comes back to after a disarm."""
        try:
            number = self.modes.number(name)
        except KeyError:
            return f"Flight mode {name} not available"
        _, behaviour = self.modes.lookup(number) or ("", "")
        enabled = self.flavor != "ardupilot" or self.params["FOLL_ENABLE"]
        if behaviour == modes.FOLLOW and not enabled:
            return follow.REFUSED
        if now is not None:
            refusal = self.failsafes.mode_refusal(behaviour, now)
            if refusal:
                return refusal
        self.mode_name, self.custom_mode = name, number
        if not failsafe and name not in PX4_NOT_AFTER_DISARM:
            self.mode_after_disarm = name
        self.flight.enter(behaviour)
        return None

    def set_custom_mode(self, custom_mode: int, now: float) -> str | None:
        found = self.modes.lookup(custom_mode)
        if found is None:
            return f"Flight mode {custom_mode} not available"
        return self.set_mode(found[0], now)

    # --- incoming messages ----------------------------------------------------------------

    def _handler_table(self) -> dict[str, Callable[[Any, float], list[Any]]]:
        table: dict[str, Callable[[Any, float], list[Any]]] = {
            "HEARTBEAT": self._on_heartbeat,
            "COMMAND_LONG": lambda m, now: mavlink_commands.handle(self, m, now),
            "COMMAND_INT": lambda m, now: mavlink_commands.handle(self, m, now),
            "SET_MODE": lambda m, now: mavlink_commands.handle_set_mode(self, m, now),
            "REQUEST_DATA_STREAM": self._on_request_data_stream,
            "SET_POSITION_TARGET_LOCAL_NED": lambda m, now: mavlink_setpoints.on_setpoint(
                self, m, now
            ),
            "SET_POSITION_TARGET_GLOBAL_INT": lambda m, now: mavlink_setpoints.on_setpoint(
                self, m, now
            ),
            "FOLLOW_TARGET": lambda m, now: mavlink_setpoints.on_follow_target(self, m, now),
            "GLOBAL_POSITION_INT": lambda m, now: mavlink_setpoints.on_beacon(self, m, now),
            "RC_CHANNELS_OVERRIDE": self._on_rc_override,
            "TIMESYNC": lambda m, now: mavlink_services.handle_timesync(self, m, now),
        }
        for kind in mavlink_services.PARAM_TYPES:
            table[kind] = lambda m, now: mavlink_services.handle_param(self, m, now)
        for kind in mavlink_services.MISSION_TYPES:
            table[kind] = lambda m, now: mavlink_services.handle_mission(self, m, now)
        return table

    def _on_heartbeat(self, msg: Any, now: float) -> list[Any]:
        if msg.type == M.MAV_TYPE_GCS:
            self.last_gcs_heartbeat = now
        return []

    def _on_request_data_stream(self, msg: Any, now: float) -> list[Any]:
        if msg.target_system in (0, self.mav.srcSystem):
            self.streams.request_data_stream(msg.req_stream_id, msg.req_message_rate,
                                             bool(msg.start_stop))  # fmt: skip
        return []

    def _on_rc_override(self, msg: Any, now: float) -> list[Any]:
        if msg.get_srcSystem() == int(self.params["SYSID_MYGCS"]):
            self.failsafes.rc8_override(msg.chan8_raw, now)
        return []
