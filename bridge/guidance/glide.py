"""The glide: an accepted frame never moves the predicted points by more than a margin at once.

When a new fix puts a point further than ``band_m`` from where the previous fix put it (the
gate re-anchored on a new track, or a frame came after a long gap) the difference beyond the
band is kept as an offset on that point, and the offset shrinks at ``speed_m_s``. So the
set-point moves with the platform's predicted motion plus at most ``speed_m_s``: a re-anchor
glides instead of throwing the helicopter across the deck. Pure: times are passed in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from protocol.geodesy import local_offset
from protocol.messages import LatLon

Offset = tuple[float, float]


class Glide:
    """Per-point (north_m, east_m) offsets, each shrinking at ``speed_m_s`` from ``time_s``."""

    def __init__(self, speed_m_s: float, band_m: float) -> None:
        self.speed_m_s = speed_m_s
        self.band_m = band_m
        self._time_s = 0.0
        self._offsets: tuple[Offset, ...] = ()

    def offset(self, point_no: int, at_s: float) -> Offset:
        """What to add to point ``point_no``'s prediction at ``at_s``."""
        if not self._offsets:
            return 0.0, 0.0
        n, e = self._offsets[point_no - 1]
        size = math.hypot(n, e)
        if size == 0.0:
            return 0.0, 0.0
        left = size - self.speed_m_s * max(at_s - self._time_s, 0.0)
        if left <= 0.0:
            return 0.0, 0.0
        return n * left / size, e * left / size

    def moved(self, at_s: float, before: Sequence[LatLon], after: Sequence[LatLon]) -> None:
        """A new fix moved the points from ``before`` to ``after`` (both predicted to ``at_s``)."""
        offsets: list[Offset] = []
        for k, ((lat0, lon0), (lat1, lon1)) in enumerate(zip(before, after, strict=True), 1):
            cn, ce = self.offset(k, at_s)
            dn, de = _beyond(*local_offset(lat1, lon1, lat0, lon0), self.band_m)
            offsets.append((cn + dn, ce + de))
        self._time_s = at_s
        self._offsets = tuple(offsets) if any(n or e for n, e in offsets) else ()


def _beyond(n: float, e: float, band_m: float) -> Offset:
    """The part of (n, e) beyond ``band_m`` (zero inside it)."""
    d = math.hypot(n, e)
    if d <= band_m:
        return 0.0, 0.0
    k = 1.0 - band_m / d
    return n * k, e * k
