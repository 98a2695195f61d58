"""The platform's GPS receiver and INS heading, with the error models of their fix qualities.

A fix describes the antenna ``latency_s`` before it is output. Its error is white noise plus a
slowly wandering bias, a first-order Gauss-Markov process per axis (time constant ``bias_tau_s``,
steady-state 1-sigma ``bias_sigma_m``), so that plain GPS drifts by metres over minutes while an
RTK fixed solution stays within a centimetre or two. Satellites and HDOP follow the quality.
Everything draws from one seeded ``random.Random``, so a run repeats exactly.

GPS time in the simulated world runs with the run's clock: at clock time ``t`` it is
``SIM_GPS_WEEK`` and ``tow_start_ms`` (``SIM_TOW_START_MS``) plus ``t``. A fix's
``gps_tow_ms`` is the GPS time it was valid at, and the simulated helicopter's SYSTEM_TIME
(``sim_unix_usec``) tells the same time in UTC, as a GPS-disciplined autopilot clock does.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Final

#: The simulated world's GPS week and time of week at clock time 0.
SIM_GPS_WEEK: Final = 2400
SIM_TOW_START_MS: Final = 259_200_000
#: The GPS epoch (1980-01-06) in Unix seconds, and GPS time's lead on UTC (leap seconds).
GPS_EPOCH_UNIX_S: Final = 315_964_800
GPS_UTC_LEAP_S: Final = 18


def sim_unix_usec(clock_s: float) -> int:
    """The simulated world's UTC time at clock time ``clock_s``, in Unix microseconds."""
    gps_s = SIM_GPS_WEEK * 604_800 + SIM_TOW_START_MS / 1000.0 + clock_s
    return round((GPS_EPOCH_UNIX_S + gps_s - GPS_UTC_LEAP_S) * 1e6)


#: MAVLink GPS_FIX_TYPE values used here.
FIX_NONE: Final = 1
FIX_3D: Final = 3
FIX_DGPS: Final = 4
FIX_RTK_FLOAT: Final = 5
FIX_RTK_FIXED: Final = 6


@dataclass(frozen=True, slots=True)
class GpsQuality:
    """One fix quality: per-axis 1-sigma white noise and wandering bias, satellites, HDOP."""

    name: str
    fix_type: int
    noise_m: float
    bias_sigma_m: float
    bias_tau_s: float
    vertical_factor: float
    velocity_noise_m_s: float
    satellites: int
    hdop: float

    @property
    def total_sigma_m(self) -> float:
        """Per-axis 1-sigma of the whole error (noise and bias together)."""
        return math.hypot(self.noise_m, self.bias_sigma_m)


QUALITIES: Final[dict[str, GpsQuality]] = {
    "rtk": GpsQuality("rtk", FIX_RTK_FIXED, 0.010, 0.003, 60.0, 2.0, 0.01, 18, 0.7),
    "float": GpsQuality("float", FIX_RTK_FLOAT, 0.060, 0.15, 30.0, 2.0, 0.02, 15, 0.9),
    "dgps": GpsQuality("dgps", FIX_DGPS, 0.25, 0.40, 120.0, 2.0, 0.05, 12, 1.1),
    "gps": GpsQuality("gps", FIX_3D, 0.60, 2.00, 300.0, 1.8, 0.10, 9, 1.6),
}


@dataclass(frozen=True, slots=True)
class GpsFix:
    """One fix: the antenna (or wherever it stands) at ``valid_time_s``, output later."""

    valid_time_s: float
    north_m: float
    east_m: float
    alt_m: float
    v_north_m_s: float
    v_east_m_s: float
    gps_tow_ms: int
    fix_type: int
    satellites: int
    hdop: float


class _GaussMarkov:
    """First-order Gauss-Markov process with a given steady-state sigma and time constant."""

    __slots__ = ("_a", "_b", "value")

    def __init__(self, sigma: float, tau_s: float, dt_s: float, rng: random.Random) -> None:
        self._a = math.exp(-dt_s / tau_s)
        self._b = sigma * math.sqrt(1.0 - self._a * self._a)
        self.value = rng.gauss(0.0, sigma)

    def step(self, rng: random.Random) -> float:
        self.value = self._a * self.value + self._b * rng.gauss(0.0, 1.0)
        return self.value


class GpsModel:
    """Turns the antenna's true position into fixes of a chosen quality, at ``rate_hz``.

    After a dropout an RTK fixed receiver reports RTK float for ``reconverge_s``.
    """

    WEEK_MS: Final = 604_800_000

    def __init__(
        self,
        quality: GpsQuality,
        rng: random.Random,
        *,
        rate_hz: float = 20.0,
        latency_s: float = 0.05,
        tow_start_ms: int = SIM_TOW_START_MS,
        reconverge_s: float = 10.0,
    ) -> None:
        self.rate_hz = rate_hz
        self.latency_s = latency_s
        #: The clock time that ``valid_time_s`` counts from (the world's first step).
        self.clock_origin_s = 0.0
        self.reconverge_s = reconverge_s
        self._rng = rng
        self._tow0 = tow_start_ms
        self._dropouts: list[tuple[float, float]] = []
        self._degraded_until = -math.inf
        self.set_quality(quality)

    def set_quality(self, quality: GpsQuality) -> None:
        """Switch to another fix quality (its bias starts afresh)."""
        self.quality = q = quality
        dt = 1.0 / self.rate_hz
        self._bias = tuple(
            _GaussMarkov(q.bias_sigma_m * f, q.bias_tau_s, dt, self._rng)
            for f in (1.0, 1.0, q.vertical_factor)
        )
        self._sats = q.satellites

    def add_dropout(self, start_s: float, duration_s: float) -> None:
        """No fix for fixes valid in [start_s, start_s + duration_s)."""
        if duration_s <= 0:
            raise ValueError(f"dropout duration must be positive, got {duration_s}")
        self._dropouts.append((start_s, start_s + duration_s))

    def in_dropout(self, valid_time_s: float) -> bool:
        return any(a <= valid_time_s < b for a, b in self._dropouts)

    def fix(
        self,
        valid_time_s: float,
        true_ne_alt: tuple[float, float, float],
        true_v_ne: tuple[float, float],
    ) -> GpsFix | None:
        """The fix of a position valid at ``valid_time_s``; None in a dropout."""
        rng = self._rng
        bn, be, bu = (b.step(rng) for b in self._bias)
        self._wander_satellites()
        if self.in_dropout(valid_time_s):
            # An RTK receiver needs time to fix its ambiguities again after losing lock.
            self._degraded_until = valid_time_s + 1.0 / self.rate_hz + self.reconverge_s
            return None
        q = self.quality
        noise = q.noise_m
        if q.fix_type == FIX_RTK_FIXED and valid_time_s < self._degraded_until:
            q = QUALITIES["float"]
            noise = q.total_sigma_m  # the float solution's error, about the fixed one's bias
        n, e, alt = true_ne_alt
        tow = (self._tow0 + round((self.clock_origin_s + valid_time_s) * 1000.0)) % self.WEEK_MS
        return GpsFix(
            valid_time_s,
            n + bn + rng.gauss(0.0, noise),
            e + be + rng.gauss(0.0, noise),
            alt + bu + rng.gauss(0.0, noise * q.vertical_factor),
            true_v_ne[0] + rng.gauss(0.0, q.velocity_noise_m_s),
            true_v_ne[1] + rng.gauss(0.0, q.velocity_noise_m_s),
            tow,
            q.fix_type,
            self._sats,
            self.hdop,
        )

    @property
    def satellites(self) -> int:
        return self._sats

    @property
    def hdop(self) -> float:
        """HDOP grows as satellites drop below the quality's nominal count."""
        q = self.quality
        return round(q.hdop * math.sqrt(q.satellites / self._sats), 2)

    def _wander_satellites(self) -> None:
        # About one change every ten seconds, within 3 of the nominal count.
        if self._rng.random() < 0.1 / self.rate_hz:
            nominal = self.quality.satellites
            self._sats = min(nominal + 3, max(nominal - 3, self._sats + self._rng.choice((-1, 1))))


class InsHeading:
    """INS heading and yaw rate: truth plus a small constant bias and white noise."""

    __slots__ = ("_rng", "bias_deg", "noise_deg", "rate_noise_deg_s")

    def __init__(
        self,
        rng: random.Random,
        *,
        bias_deg: float = 0.15,
        noise_deg: float = 0.05,
        rate_noise_deg_s: float = 0.1,
    ) -> None:
        self._rng = rng
        self.bias_deg = bias_deg
        self.noise_deg = noise_deg
        self.rate_noise_deg_s = rate_noise_deg_s

    def heading_rad(self, true_heading_rad: float) -> float:
        return true_heading_rad + math.radians(self.bias_deg + self._rng.gauss(0.0, self.noise_deg))

    def yaw_rate_rad_s(self, true_rate_rad_s: float) -> float:
        return true_rate_rad_s + math.radians(self._rng.gauss(0.0, self.rate_noise_deg_s))
