"""Recording a running station: the consume loop, the link log lines and the status line.

``record(station, recorder, ...)`` is what the logging daemon runs and what the bridge and the
demo can run beside their own work: it takes the station's events from a bounded
subscription (a slow database never stalls a link; drops are counted and reported) at each
commit of the recorder, so a commit holds everything that arrived before it. Gaps are the
station's: a link that delivers nothing for the station's ``silence_s`` gets a ``silent``
LinkEvent (stored as ``link.silent``), its next bytes an ``active`` one (``link.active``), both
with ``gap_s``; each is logged once and the ``active`` ones are the status line's ``gaps``. Over
UDP that is the only way to see a sender stop; serial and TCP links also report down and up.
``Recording.loss_line()`` says, in one line, what a session lost (rows shed from a full
backlog, refused, unwritten at close, events the full queue dropped): the recording commands
exit 1 when there is one.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from gcs.recorder import Recorder

log = logging.getLogger("deckhand.log")


@dataclass(slots=True)
class Recording:
    """What ``record`` did, for the status line and the final report."""

    recorder: Recorder
    subscription: Any
    started: float = 0.0
    gaps: int = 0
    #: More for the status line (the pilot's latency: `` latency=0.150s(estimated)``).
    extra: Callable[[], str] | None = None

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
            + (self.extra() if self.extra is not None else "")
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


def _note(rec: Recording, event: Any) -> None:
    """The log line of a link event (data and decoded messages have none)."""
    if not hasattr(event, "kind") or hasattr(event, "msg") or hasattr(event, "data"):
        return
    if event.kind == "silent":
        log.warning("link silent link=%s for_s=%.2f", event.link, event.gap_s)
        return
    if event.kind == "active":
        rec.gaps += 1
        log.warning("link active link=%s gap_s=%.2f", event.link, event.gap_s)
        return
    # Refused input (a message's values, a stranger's bytes) is a warning, as errors are.
    refused = event.kind in ("error", "invalid", "foreign")
    bad = refused or (event.kind == "down" and event.detail != "closed")
    level = logging.WARNING if bad else logging.INFO
    log.log(level, "link event link=%s kind=%s detail=%r", event.link, event.kind, event.detail)


def _take(rec: Recording, events: Any, to_epoch: Callable[[float], float]) -> None:
    """Everything queued now into the recorder (run just before each commit)."""
    recorder = rec.recorder
    for event in events.drain():
        _note(rec, event)
        recorder.add(event, to_epoch)


async def _status(rec: Recording, station: Any, status_s: float) -> None:
    """The status line every ``status_s`` seconds of the run's clock."""
    loop = asyncio.get_running_loop()
    next_status = loop.time() + status_s
    while True:
        await asyncio.sleep(max(0.0, next_status - loop.time()))
        next_status += status_s
        log.info(rec.status_line(station))


async def record(
    station: Any,
    recorder: Recorder,
    stop: asyncio.Event,
    *,
    queue_size: int = 100_000,
    status_interval_s: float = 5.0,
    kinds: Iterable[type] | None = None,
    subscription: Any = None,
    status_extra: Callable[[], str] | None = None,
) -> Recording:
    """Record ``station`` (started) into ``recorder`` (started) until ``stop`` is set.

    Pass a ``subscription`` made before ``station.start()`` to keep the links' first ``up``
    events too, and stop the station before setting ``stop`` to keep their last ``down``
    events: ``record`` then takes everything still queued and flushes.
    """
    sub = subscription or station.subscribe("recorder", maxsize=queue_size, kinds=kinds)
    rec = Recording(recorder, sub, station.now(), extra=status_extra)
    recorder.pre_flush = lambda: _take(rec, sub, station.wall_time)
    watcher = asyncio.create_task(_status(rec, station, status_interval_s), name="status")
    try:
        await stop.wait()
    finally:
        watcher.cancel()
        await asyncio.gather(watcher, return_exceptions=True)
        sub.close()
        await recorder.flush()  # takes what is still queued, then writes it
        recorder.pre_flush = None
    return rec
