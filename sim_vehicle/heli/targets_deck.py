"""A deck from the platform's own frames: ``deckhand sim heli --deck-from URL``.

In the demo the simulated helicopter reads the simulated platform's truth (``PlatformSim`` is its
``Deck``). Run as its own process it has no such object, so it listens to the platform's TARGETS
(and STATUS, where the link carries them) on a link of its own, as a second receiver of the
platform's radio would, and judges its grabs and releases against them: the bucket points of the
newest frame, moved on to the present at each point's own velocity (the frame's velocity plus the
turn about the points' centre; the turn rate is the least-squares slope of the last
``TURN_WINDOW_S`` of headings, which a single frame-to-frame difference would make ten times
noisier) over the frame's age (since its arrival, plus its transmission at ``PLATFORM_BAUD`` and the
platform's ``FIX_LATENCY_S``: ``bridge.rig``, the simulated platform's values). The deck's height is
the STATUS antenna's (averaged) less ``ANTENNA_ABOVE_DECK_M``, or, with no STATUS heard (``deckhand
sim platform --out`` sends TARGETS only), the take-off point's height plus ``DECK_ABOVE_GROUND_M``.
These are the platform's GPS fixes, not its truth: a few centimetres of RTK noise, the price of two
processes (on a steady turn 2 cm median, 4 cm p95 of position; 6 and 10 cm/s of velocity), and the
turn rate lags where a turn begins (up to 1 m/s off for a moment at the line course's 6 m U-turns,
where the mission's turn gate keeps its grabs away anyway).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence

from bridge.rig import ANTENNA_ABOVE_DECK_M, DECK_ABOVE_GROUND_M, FIX_LATENCY_S, PLATFORM_BAUD
from protocol.decoder import Decoder
from protocol.geodesy import local_offset, local_point
from protocol.messages import Status, Targets

TARGETS_BYTES = 57  # envelope and payload on the wire
#: A frame older than this describes no deck any more (the platform is silent).
STALE_S = 1.0
TURN_WINDOW_S = 0.3
#: STATUS altitudes are averaged (each new one moves the mean by this share): vertical RTK noise.
ALT_SMOOTHING = 0.1


class TargetsDeck:
    """``sim_vehicle.deck.Deck`` from the platform's frames; ``on_data`` is a link's callback."""

    def __init__(self, clock: Callable[[], float], ground_alt_m: float) -> None:
        self.clock = clock
        self.decoder = Decoder()
        self.frame: Targets | None = None
        self.arrival_s = 0.0
        self.turn_rad_s = 0.0
        self._headings: deque[tuple[float, float]] = deque()  # (arrival, unwrapped rad)
        self.status_alt_m: float | None = None
        self.ground_alt_m = ground_alt_m

    def on_data(self, data: bytes, now: float) -> None:
        for msg in self.decoder.feed(data):
            if isinstance(msg, Targets):
                self._take(msg, now)
            elif isinstance(msg, Status):
                alt, old = msg.antenna_alt_m, self.status_alt_m  # the deck does not move up
                self.status_alt_m = alt if old is None else old + ALT_SMOOTHING * (alt - old)

    def _take(self, frame: Targets, now: float) -> None:
        h, old = self._headings, self.frame
        heading = math.radians(frame.heading_deg)
        if old is not None and h:
            step = (frame.heading_deg - old.heading_deg + 180.0) % 360.0 - 180.0
            heading = h[-1][1] + math.radians(step)
        h.append((now, heading))
        while now - h[0][0] > TURN_WINDOW_S:
            h.popleft()
        self.turn_rad_s = _slope(h)
        self.frame, self.arrival_s = frame, now

    def _age_s(self) -> float:
        return self.clock() - self.arrival_s + TARGETS_BYTES * 10.0 / PLATFORM_BAUD + FIX_LATENCY_S

    def _fresh(self) -> Targets | None:
        frame = self.frame
        return frame if frame is not None and self._age_s() <= STALE_S else None

    def _arms(self, frame: Targets) -> list[tuple[float, float]]:
        """Each point's (north, east) from the points' centre, and that centre."""
        lat0 = sum(p[0] for p in frame.points) / len(frame.points)
        lon0 = sum(p[1] for p in frame.points) / len(frame.points)
        return [local_offset(lat0, lon0, lat, lon) for lat, lon in frame.points]

    def point_velocities(self) -> Sequence[tuple[float, float]]:
        frame = self._fresh()
        if frame is None:
            return ()
        w = self.turn_rad_s
        return [(frame.v_north_m_s - w * e, frame.v_east_m_s + w * n) for n, e in self._arms(frame)]

    def point_positions(self) -> Sequence[tuple[float, float]]:
        frame = self._fresh()
        if frame is None:
            return ()
        age = self._age_s()
        moved = zip(frame.points, self.point_velocities(), strict=True)
        return [local_point(lat, lon, vn * age, ve * age) for (lat, lon), (vn, ve) in moved]

    def velocity_ne(self) -> tuple[float, float]:
        frame = self._fresh()
        return (0.0, 0.0) if frame is None else (frame.v_north_m_s, frame.v_east_m_s)

    @property
    def deck_alt_m(self) -> float:
        if self.status_alt_m is not None:
            return self.status_alt_m - ANTENNA_ABOVE_DECK_M
        return self.ground_alt_m + DECK_ABOVE_GROUND_M


def _slope(samples: Sequence[tuple[float, float]]) -> float:
    """Least-squares slope of (t, y) samples; 0 for fewer than two."""
    n = len(samples)
    if n < 2:
        return 0.0
    mt = sum(t for t, _ in samples) / n
    my = sum(y for _, y in samples) / n
    stt = sum((t - mt) ** 2 for t, _ in samples)
    return 0.0 if stt <= 0.0 else sum((t - mt) * (y - my) for t, y in samples) / stt
