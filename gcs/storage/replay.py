"""Replaying a session: its received raw chunks re-sent with their recorded spacing.

Timing is log time: chunk k goes out at ``start + (t_k - t_from) / speed`` of the loop clock,
whatever the wall clock did while it was recorded; ``speed`` 0 sends as fast as the links take
it. Outputs are chosen per link name (``NAME=URL``) or one URL for every link; links without
an output are skipped, so ``--out heli=udpout:...`` replays the helicopter alone.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

ALL = "*"


class ReplayError(Exception):
    """A replay that cannot start; one line."""


def parse_outputs(values: Sequence[str], link_names: Sequence[str]) -> dict[str, str]:
    """``--out`` values to {link name: URL}. ``NAME=URL`` for one link, ``URL`` for the rest."""
    named: dict[str, str] = {}
    default: str | None = None
    for value in values:
        name, sep, url = value.partition("=")
        if sep:
            if name not in link_names:
                known = ", ".join(link_names) or "none"
                raise ReplayError(f"--out {value}: the session has no link {name!r} ({known})")
            named[name] = url
        elif default is not None:
            raise ReplayError("--out URL (for every link) given twice; use NAME=URL per link")
        else:
            default = value
    if default is not None:
        for name in link_names:
            named.setdefault(name, default)
    return named


@dataclass(slots=True)
class ReplayCounts:
    chunks: int = 0
    bytes: int = 0
    refused: int = 0
    by_link: dict[str, int] = field(default_factory=dict)


async def replay(
    chunks: Iterable[tuple[str, float, bytes]],
    sinks: Mapping[str, Callable[[bytes], bool]],
    *,
    t_from: float,
    speed: float,
    tick: Callable[[], None] = lambda: None,
) -> ReplayCounts:
    """Send each chunk to its link's sink at its recorded offset from ``t_from``.

    A silence between ``t_from`` and the first chunk is not waited out: the first chunk goes
    at once, the rest keep their spacing from it.
    """
    loop = asyncio.get_running_loop()
    start = loop.time()
    counts = ReplayCounts()
    base: float | None = None
    for link, t_s, data in chunks:
        tick()
        sink = sinks.get(link)
        if sink is None:
            continue
        if base is None:
            base = max(t_from, t_s)
        if speed > 0:
            delay = start + (t_s - base) / speed - loop.time()
            if delay > 0:
                await asyncio.sleep(delay)
        else:
            await asyncio.sleep(0)
        if sink(data):
            counts.chunks += 1
            counts.bytes += len(data)
            counts.by_link[link] = counts.by_link.get(link, 0) + 1
        else:
            counts.refused += 1
    return counts
