"""Which messages stream at what interval: SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM.

ArduPilot sends nothing but HEARTBEAT (and STATUSTEXT) until a ground station asks; PX4 streams
a default set at once. REQUEST_DATA_STREAM's groups follow ArduPilot's SRn_ parameters.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

M = mavlink

#: the messages this vehicle can stream
STREAMABLE = frozenset(
    {
        M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
        M.MAVLINK_MSG_ID_ATTITUDE, M.MAVLINK_MSG_ID_GPS_RAW_INT, M.MAVLINK_MSG_ID_SYS_STATUS,
        M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, M.MAVLINK_MSG_ID_HOME_POSITION,
        M.MAVLINK_MSG_ID_VFR_HUD, M.MAVLINK_MSG_ID_BATTERY_STATUS,
        M.MAVLINK_MSG_ID_EKF_STATUS_REPORT, M.MAVLINK_MSG_ID_HEARTBEAT,
        M.MAVLINK_MSG_ID_SIMSTATE,
        M.MAVLINK_MSG_ID_SYSTEM_TIME,
    }
)  # fmt: skip

#: REQUEST_DATA_STREAM stream id -> messages (ArduCopter's groups)
GROUPS: dict[int, tuple[int, ...]] = {
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (
        M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
        M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    ),
    M.MAV_DATA_STREAM_POSITION: (
        M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    ),
    # ArduCopter's EXTRA1 carries SIMSTATE (the simulator's truth) in SITL, just after ATTITUDE.
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE, M.MAVLINK_MSG_ID_SIMSTATE),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (
        M.MAVLINK_MSG_ID_BATTERY_STATUS, M.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
        M.MAVLINK_MSG_ID_HOME_POSITION, M.MAVLINK_MSG_ID_SYSTEM_TIME,
    ),
}  # fmt: skip

#: PX4's default stream (message -> Hz), and the default of SET_MESSAGE_INTERVAL(0)
PX4_DEFAULTS: dict[int, float] = {
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 20.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
}
DEFAULT_HZ = 4.0
MAX_HZ = 50.0


class Streams:
    """Per-message intervals and when each is next due."""

    def __init__(self, flavor: str) -> None:
        self.flavor = flavor
        self.interval_s: dict[int, float] = {M.MAVLINK_MSG_ID_HEARTBEAT: 1.0}
        self._next: dict[int, float] = {}
        if flavor == "px4":
            for msg_id, hz in PX4_DEFAULTS.items():
                self.interval_s[msg_id] = 1.0 / hz
        if flavor == "ardupilot":
            self.streamable = STREAMABLE
        else:
            self.streamable = STREAMABLE - {M.MAVLINK_MSG_ID_EKF_STATUS_REPORT}

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL: -1 stops, 0 restores the default; False for what cannot stream."""
        if msg_id not in self.streamable:
            return False
        if interval_us < 0:
            self.interval_s.pop(msg_id, None)
        elif interval_us == 0:
            default = PX4_DEFAULTS.get(msg_id) if self.flavor == "px4" else None
            if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
                default = 1.0
            self.interval_s[msg_id] = 1.0 / (default or DEFAULT_HZ)
        else:
            self.interval_s[msg_id] = max(1.0 / MAX_HZ, interval_us / 1e6)
        self._next.pop(msg_id, None)
        return True

    def request_data_stream(self, stream_id: int, rate_hz: float, start: bool) -> None:
        """REQUEST_DATA_STREAM: a group (or all, stream 0) at a rate, or stopped."""
        ids = (
            {m for g in GROUPS.values() for m in g}
            if stream_id == M.MAV_DATA_STREAM_ALL
            else set(GROUPS.get(stream_id, ()))
        )
        for msg_id in ids & self.streamable:
            if start and rate_hz > 0:
                self.set_interval(msg_id, 1e6 / min(rate_hz, MAX_HZ))
            else:
                self.set_interval(msg_id, -1)

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL's answer: microseconds, -1 when not streamed."""
        s = self.interval_s.get(msg_id)
        return -1 if s is None else round(s * 1e6)

    def due(self, now: float) -> list[int]:
        """Messages due now, in message id order (a fixed order, as ArduPilot sends a stream:
        ATTITUDE just before SIMSTATE, so a listener can time SIMSTATE by it); each is
        rescheduled one interval on (not bunched after a gap)."""
        out = []
        for msg_id, interval in self.interval_s.items():
            t = self._next.get(msg_id)
            if t is None or now >= t:
                out.append(msg_id)
                base = now if t is None or now - t > interval else t
                self._next[msg_id] = base + interval
        return sorted(out)
