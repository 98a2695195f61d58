"""Recording a running station: the consume loop, gap detection and the status line.

``record(station, recorder, ...)`` is what the logging daemon runs and what the bridge and the
demo can run beside their own work: it takes the station's events from a bounded
subscription (a slow database never stalls a link; drops are counted and reported) at each
commit of the recorder, so a commit holds everything that arrived before it, and notes
silences. A link that delivers nothing for ``silence_s`` gets a
``link.silent`` event; its next bytes a ``link.resumed`` event with the gap's length. Over UDP
that is the only way to see a sender stop; serial and TCP links also report down and up.
``Recording.loss_line()`` says, in one line, what a session lost (rows shed from a full
backlog, refused, unwritten at close, events the full queue dropped): the recording commands
exit 1 when there is one.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from gcs.recorder import Recorder

log = logging.getLogger("deckhand.log")


@dataclass(slots=True)
class SilenceWatch:
    """Per-link last-arrival times (loop time) and which links are silent now."""

    silence_s: float
    last: dict[str, float] = field(default_factory=dict)
    silent: set[str] = field(default_factory=set)

    def seen(self, link: str, t: float) -> float | None:
        """Data on ``link`` at ``t``; returns the gap's length if the link was silent."""
        prev = self.last.get(link)
        self.last[link] = t
        if link in self.silent and prev is not None:
            self.silent.discard(link)
            return t - prev
        return None

    def check(self, now: float) -> list[tuple[str, float]]:
        """Links that have just gone silent, with the time of their last data."""
        out = []
        for link, t in self.last.items():
            if link not in self.silent and now - t >= self.silence_s:
                self.silent.add(link)
                out.append((link, t))
        return out


@dataclass(slots=True)
class Recording:
    """What ``record`` did, for the status line and the final report."""

    recorder: Recorder
    watch: SilenceWatch
    subscription: Any
    started: float = 0.0
    gaps: int = 0

    def status_line(self, station: Any) -> str:
        rec = self.recorder
        links = "; ".join(s.line() for s in station.stats().values())
        shed = rec.backlog.total_shed
        by_table = f' shed="{_counts(rec.rows_shed)}"' if shed else ""
        return (
            f"status session={rec.session_id} rows={rec.total_rows} pending={rec.pending_rows} "
            f"queued={self.subscription.qsize} "
            f"commits={rec.commits} write_errors={rec.write_errors} rows_shed={shed}{by_table} "
            f'queue_dropped={self.subscription.dropped} gaps={self.gaps} links="{links}"'
        )

    def loss_line(self) -> str | None:
        """What the session lost, in one line; None when everything recorded was written."""
        return loss_line(self.recorder, int(self.subscription.dropped))


def loss_line(recorder: Recorder, dropped: int = 0) -> str | None:
    """One line on what ``recorder``'s session lost (``dropped``: events the queue dropped)."""
    lost = recorder.lost_rows()
    parts = []
    if "shed" in lost:
        parts.append(f"{lost['shed']} shed from the full backlog ({_counts(recorder.rows_shed)})")
    if "refused" in lost:
        parts.append(f"{lost['refused']} refused by the database")
    if "unwritten" in lost:
        parts.append(f"{lost['unwritten']} unwritten at close")
    if dropped:
        parts.append(f"{dropped} events dropped by the full queue")
    if not recorder.session_closed:
        parts.append("the session was not marked ended")
    if not parts:
        return None
    why = f" (last database error: {recorder.last_error})" if recorder.last_error else ""
    return f"session {recorder.session_id} is incomplete: " + ", ".join(parts) + why


def _counts(by_table: dict[str, int]) -> str:
    return " ".join(f"{table}={n}" for table, n in sorted(by_table.items()) if n)


def _note(rec: Recording, event: Any, to_epoch: Callable[[float], float]) -> None:
    if hasattr(event, "data") and not getattr(event, "outgoing", False):
        gap = rec.watch.seen(event.link, event.t)
        if gap is not None:
            rec.gaps += 1
            rec.recorder.event(to_epoch(event.t), "link.resumed", event.link, {"gap_s": gap})
            log.warning("link resumed link=%s gap_s=%.2f", event.link, gap)
    elif hasattr(event, "kind") and not hasattr(event, "msg"):
        # Refused input (a message's values, a stranger's bytes) is a warning, as errors are.
        refused = event.kind in ("error", "invalid", "foreign")
        bad = refused or (event.kind == "down" and event.detail != "closed")
        level = logging.WARNING if bad else logging.INFO
        log.log(level, "link event link=%s kind=%s detail=%r", event.link, event.kind, event.detail)


def _take(rec: Recording, events: Any, to_epoch: Callable[[float], float]) -> None:
    """Everything queued now into the recorder (run just before each commit)."""
    recorder = rec.recorder
    for event in events.drain():
        _note(rec, event, to_epoch)
        recorder.add(event, to_epoch)


async def _watch(rec: Recording, station: Any, status_s: float, period_s: float) -> None:
    loop = asyncio.get_running_loop()
    next_status = loop.time() + status_s
    while True:
        await asyncio.sleep(period_s)
        now = loop.time()
        for link, last in rec.watch.check(now):
            detail = {"last_data_s": station.wall_time(last), "silence_s": rec.watch.silence_s}
            rec.recorder.event(station.wall_time(now), "link.silent", link, detail)
            log.warning("link silent link=%s for_s=%.2f", link, now - last)
        if now >= next_status:
            next_status += status_s
            log.info(rec.status_line(station))


async def record(
    station: Any,
    recorder: Recorder,
    stop: asyncio.Event,
    *,
    queue_size: int = 100_000,
    silence_s: float = 2.0,
    status_interval_s: float = 5.0,
    kinds: Iterable[type] | None = None,
    subscription: Any = None,
) -> Recording:
    """Record ``station`` (started) into ``recorder`` (started) until ``stop`` is set.

    Pass a ``subscription`` made before ``station.start()`` to keep the links' first ``up``
    events too, and stop the station before setting ``stop`` to keep their last ``down``
    events: ``record`` then takes everything still queued and flushes.
    """
    sub = subscription or station.subscribe("recorder", maxsize=queue_size, kinds=kinds)
    rec = Recording(recorder, SilenceWatch(silence_s), sub, station.now())
    recorder.pre_flush = lambda: _take(rec, sub, station.wall_time)
    period = min(0.5, silence_s / 4, status_interval_s)
    watcher = asyncio.create_task(_watch(rec, station, status_interval_s, period), name="watch")
    try:
        await stop.wait()
    finally:
        watcher.cancel()
        await asyncio.gather(watcher, return_exceptions=True)
        sub.close()
        await recorder.flush()  # takes what is still queued, then writes it
        recorder.pre_flush = None
    return rec
