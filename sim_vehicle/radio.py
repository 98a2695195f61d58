"""A radio modem (or serial line) model for any link: baud rate, bit errors, loss, latency.

Pure: frames go in with their send time, ``(delivery_time_s, bytes)`` comes out. Bytes take
their transmission time (``bits_per_byte`` per byte, 10 for 8N1): a frame starts when the
line is free, so frames queued behind each other are serialised, and it is delivered whole
when its last byte has arrived plus ``latency_s``. A 57-byte TARGETS frame at 57,600 baud
arrives 57 * 10 / 57600 = 9.9 ms after its first byte was sent, no sooner. Bit errors flip
data bits independently with probability ``ber``; ``loss`` drops whole frames (they still
took their time on the air). A frame that would wait longer than ``buffer_s`` behind the
frames before it overflows the modem's buffer and is dropped.

Beyond the modem (a network bridge to the radio, a busy station): ``jitter_s`` delays each
frame by a further uniform 0..jitter_s, and ``burst_s`` holds frames and hands them over
together at the next multiple of ``burst_s`` of the clock (a bridge that forwards in batches:
at 20 Hz, ``burst_s=0.5`` delivers TARGETS ten at a time). Neither reorders frames: a frame is
never delivered before the one sent ahead of it, as on a serial line or a TCP bridge. SiK
radios (ArduPilot's SiK firmware: time-division half-duplex with frequency hopping, each side
sending only in its own slot) add this kind of delay and bunching of their own
(ardupilot.org, "SiK Radio - Advanced Configuration").
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Final

DEFAULT_BAUD: Final = 57_600
#: The least gap between two deliveries, so that frames handed over together keep their order.
ORDER_S: Final = 1e-6


@dataclass(frozen=True, slots=True)
class RadioConfig:
    """One direction of a radio link."""

    baud: int = DEFAULT_BAUD
    bits_per_byte: int = 10
    ber: float = 0.0
    loss: float = 0.0
    latency_s: float = 0.0
    buffer_s: float = 1.0
    jitter_s: float = 0.0
    burst_s: float = 0.0

    def __post_init__(self) -> None:
        if self.baud <= 0:
            raise ValueError(f"baud must be positive, got {self.baud}")
        if not 0.0 <= self.ber < 0.5:
            raise ValueError(f"bit error rate must be in [0, 0.5), got {self.ber:g}")
        if not 0.0 <= self.loss <= 1.0:
            raise ValueError(f"loss must be in [0, 1], got {self.loss:g}")
        for name, value in (("latency", self.latency_s), ("jitter", self.jitter_s),
                            ("burst period", self.burst_s)):  # fmt: skip
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a non-negative number of seconds, got {value:g}")

    def transmission_time_s(self, nbytes: int) -> float:
        return nbytes * self.bits_per_byte / self.baud


@dataclass(slots=True)
class RadioStats:
    """What the model did to the frames it was given."""

    frames_in: int = 0
    frames_out: int = 0
    frames_lost: int = 0
    frames_overflowed: int = 0
    frames_corrupted: int = 0
    bits_flipped: int = 0
    bytes_in: int = 0


class Radio:
    """One direction of a link through a modem; ``send`` returns what arrives and when."""

    __slots__ = ("_busy_until", "_last_delivery", "_log1m", "_rng", "config", "stats")

    def __init__(self, config: RadioConfig | None = None, rng: random.Random | None = None) -> None:
        self.config = config or RadioConfig()
        self._rng = rng or random.Random(0)
        self._busy_until = -math.inf
        self._last_delivery = -math.inf
        self._log1m = math.log1p(-self.config.ber) if self.config.ber > 0 else 0.0
        self.stats = RadioStats()

    @property
    def busy_until(self) -> float:
        """When the line is free again."""
        return self._busy_until

    def send(self, data: bytes, now: float) -> tuple[float, bytes] | None:
        """Put a frame on the line at ``now``; its (delivery time, bytes), or None if lost."""
        cfg = self.config
        st = self.stats
        st.frames_in += 1
        st.bytes_in += len(data)
        start = max(now, self._busy_until)
        if start - now > cfg.buffer_s:
            st.frames_overflowed += 1
            return None
        end = start + len(data) * cfg.bits_per_byte / cfg.baud
        self._busy_until = end
        if cfg.loss > 0.0 and self._rng.random() < cfg.loss:
            st.frames_lost += 1
            return None
        if cfg.ber > 0.0:
            data = self._corrupt(data)
        st.frames_out += 1
        return self._delivery_time(end + cfg.latency_s), data

    def _delivery_time(self, arrival_s: float) -> float:
        """``arrival_s`` with the jitter and batching beyond the modem, in order."""
        cfg = self.config
        if cfg.jitter_s > 0.0:
            arrival_s += self._rng.uniform(0.0, cfg.jitter_s)
        if cfg.burst_s > 0.0:
            arrival_s = math.ceil(arrival_s / cfg.burst_s) * cfg.burst_s
        # Strictly after the frame before: the loop's timers do not keep equal times in order.
        arrival_s = max(arrival_s, self._last_delivery + ORDER_S)
        self._last_delivery = arrival_s
        return arrival_s

    def _corrupt(self, data: bytes) -> bytes:
        """Flip each of the 8 data bits of every byte with probability ``ber``."""
        nbits = len(data) * 8
        rng = self._rng
        # Geometric gaps between flipped bits: one draw per flip, not per bit.
        pos = int(math.log(1.0 - rng.random()) / self._log1m)
        if pos >= nbits:
            return data
        out = bytearray(data)
        flips = 0
        while pos < nbits:
            out[pos >> 3] ^= 1 << (pos & 7)
            flips += 1
            pos += 1 + int(math.log(1.0 - rng.random()) / self._log1m)
        self.stats.bits_flipped += flips
        self.stats.frames_corrupted += 1
        return bytes(out)
