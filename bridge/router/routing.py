"""Who gets a message: mavlink-router's rules, sans-IO.

Each link (the vehicle link and every endpoint) remembers the (system, component) pairs it has
been heard from. A message from one link goes to each other link that accepts it, as
mavlink-router's ``Endpoint::accept_msg`` decides (src/mavlink-router/endpoint.cpp):

- never back where it came from: not to its own link, nor to a link that has been heard from
  the same (system, component) (a loop);
- a broadcast (no target field, or target system 0) goes everywhere;
- one addressed to (system, component) goes where that pair was heard; with component 0,
  where any component of that system was heard; to nobody else.

deckhand adds one rule: a message addressed to deckhand's own system (the pilot's, 255 by
default) is for deckhand and does not go to the vehicle.
"""

from __future__ import annotations

from typing import Any

Pair = tuple[int, int]
NO_TARGET = -1


def target_of(msg: Any) -> Pair:
    """The message's (target_system, target_component); -1 where it has no such field."""
    system = getattr(msg, "target_system", None)
    component = getattr(msg, "target_component", None)
    return (
        NO_TARGET if system is None else int(system),
        NO_TARGET if component is None else int(component),
    )


class Routes:
    """The pairs heard on each link, and the destinations of a message."""

    def __init__(self, vehicle_link: str, own: Pair) -> None:
        self.vehicle_link = vehicle_link
        self.own = own
        self._heard: dict[str, set[Pair]] = {}
        self._systems: dict[str, set[int]] = {}

    def heard(self, link: str, source: Pair) -> None:
        """``link`` carried a message from ``source``."""
        pairs = self._heard.setdefault(link, set())
        if source not in pairs:
            pairs.add(source)
            self._systems.setdefault(link, set()).add(source[0])

    def accepts(self, link: str, source: Pair, target: Pair) -> bool:
        """Whether ``link`` should get a message from ``source`` addressed to ``target``."""
        if source in self._heard.get(link, ()):
            return False  # heard from there: sending it back would loop
        system, component = target
        if system in (0, NO_TARGET):
            return True
        if link == self.vehicle_link and system == self.own[0]:
            return False  # for deckhand: it stays here
        if component > 0:
            return (system, component) in self._heard.get(link, ())
        return system in self._systems.get(link, ())
