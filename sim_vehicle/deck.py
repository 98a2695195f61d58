"""The seam between the two simulators: the platform's true deck, as the helicopter's hook sees it.

The simulated platform implements ``Deck``; the simulated helicopter's cargo model reads it to
decide whether a grab or a release succeeds. Positions are the simulator's truth, not what the
GPS reports.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol


class Deck(Protocol):
    """The moving platform's true state, at the current simulation time."""

    def point_positions(self) -> Sequence[tuple[float, float]]:
        """True (lat_deg, lon_deg) of bucket points 1..8 (1-4 grab, 5-8 place)."""
        ...

    def velocity_ne(self) -> tuple[float, float]:
        """True platform velocity (north_m_s, east_m_s) of the car's centre."""
        ...

    def point_velocities(self) -> Sequence[tuple[float, float]]:
        """True (north_m_s, east_m_s) of bucket points 1..8: in a turn each point moves at its
        own speed, not the centre's."""
        ...

    @property
    def deck_alt_m(self) -> float:
        """Height above mean sea level of the deck surface on which the buckets stand."""
        ...


class StaticDeck:
    """A deck that stands still: for tests of the helicopter alone."""

    def __init__(self, points: Sequence[tuple[float, float]], deck_alt_m: float) -> None:
        self._points = tuple(points)
        self._deck_alt_m = deck_alt_m

    def point_positions(self) -> Sequence[tuple[float, float]]:
        return self._points

    def velocity_ne(self) -> tuple[float, float]:
        return (0.0, 0.0)

    def point_velocities(self) -> Sequence[tuple[float, float]]:
        return ((0.0, 0.0),) * len(self._points)

    @property
    def deck_alt_m(self) -> float:
        return self._deck_alt_m
