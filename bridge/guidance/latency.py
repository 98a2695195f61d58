"""The platform link's latency, estimated online from the GPS time of week that STATUS carries.

STATUS says when its fix was taken (``gps_tow_ms``, GPS time); the station knows GPS time from
the autopilot's SYSTEM_TIME (``time_unix_usec``: UTC, which ArduPilot slews to GPS time,
``libraries/AP_RTC/AP_RTC.cpp``, and PX4 reads from its real-time clock, which its GPS driver
sets; ``src/modules/mavlink/streams/SYSTEM_TIME.hpp``), or from its own wall clock when that is
synchronised (``LinkTiming.station_clock_synced``). A STATUS's latency is then its arrival in
GPS time less its fix time, less its time on the line (and that of a TARGETS it queued behind):
what ``LinkTiming.fix_latency_s`` stands for, the radio's buffering and the platform's own
delay from fix to first byte together.

Both clocks are read through links that only ever delay: a SYSTEM_TIME sample makes the GPS
clock look behind by its own transport delay, so the latest-looking offset is kept (the largest
of a window), and a STATUS looks later by its jitter, so the estimate is the least latency of a
window, as the jitter correction of the TARGETS stream takes the least transport delay
(``targeting.JitterCorrection``). The vehicle link's own least delay is not known: the
estimate is short by it (a few milliseconds on a wire or a fast radio).
"""

from __future__ import annotations

from collections import deque
from typing import Final

#: 1980-01-06 00:00 UTC, the GPS epoch, in Unix seconds.
GPS_EPOCH_UNIX_S: Final = 315_964_800
#: GPS time is ahead of UTC by the leap seconds since 1980: 18 since 2017-01-01.
GPS_UTC_LEAP_S: Final = 18
WEEK_S: Final = 604_800.0
#: A STATUS whose GPS fix is no fix (GPS_FIX_TYPE below 2D) has no useful time.
FIX_2D: Final = 2
#: A latency sample outside this is not the link's: clocks that do not agree.
PLAUSIBLE_S: Final = (-0.02, 2.0)
#: How long after the first STATUS the estimate must be made (else one warning, and the
#: configured latency is flown with).
ESTIMATE_WITHIN_S: Final = 30.0


def gps_time_s(unix_s: float) -> float:
    """GPS seconds since the GPS epoch of a UTC time in Unix seconds."""
    return unix_s - GPS_EPOCH_UNIX_S + GPS_UTC_LEAP_S


class LatencyEstimator:
    """Fix-to-arrival latency from STATUS, with GPS time at the station from ``clock`` samples.

    ``estimate_s`` is None until ``needed`` samples are in; then the least of the last
    ``window``. ``why_not`` says, in a few words, why there is no estimate.
    """

    def __init__(self, window: int = 40, needed: int = 5, clock_window: int = 10) -> None:
        self.needed = needed
        self._offsets: deque[float] = deque(maxlen=clock_window)
        self._samples: deque[float] = deque(maxlen=window)
        self.statuses = 0
        self.implausible = 0

    def clock(self, gps_s: float, station_s: float) -> None:
        """GPS time ``gps_s`` (seconds since the GPS epoch) was read at station time
        ``station_s`` (a SYSTEM_TIME's arrival, or the synchronised wall clock)."""
        self._offsets.append(gps_s - station_s)

    def status(self, gps_tow_ms: int, fix_type: int, arrival_s: float, line_s: float) -> None:
        """A STATUS arrived at ``arrival_s`` after ``line_s`` on the line."""
        self.statuses += 1
        if not self._offsets or fix_type < FIX_2D:
            return
        tow_at_arrival = (arrival_s + max(self._offsets)) % WEEK_S
        age = (tow_at_arrival - gps_tow_ms / 1000.0 + WEEK_S / 2.0) % WEEK_S - WEEK_S / 2.0
        latency = age - line_s
        if not PLAUSIBLE_S[0] <= latency <= PLAUSIBLE_S[1]:
            self.implausible += 1
            return
        self._samples.append(latency)

    @property
    def estimate_s(self) -> float | None:
        if len(self._samples) < self.needed:
            return None
        return max(0.0, min(self._samples))

    @property
    def why_not(self) -> str:
        """Why there is no estimate (empty when there is one)."""
        if self.estimate_s is not None:
            return ""
        if not self._offsets:
            return (
                "no GPS time at the station (no SYSTEM_TIME from the helicopter, "
                "and the station's clock is not marked synchronised)"
            )
        if not self.statuses:
            return "no STATUS from the platform"
        if self.implausible:
            return (
                f"{self.implausible} of {self.statuses} STATUS fix times disagree with the "
                "station's GPS time by more than a link's latency"
            )
        return f"only {len(self._samples)} of {self.needed} STATUS with a GPS fix"
