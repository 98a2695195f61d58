"""The recorder's backlog: rows waiting for the database, bounded in rows and in seconds.

While the database keeps up, the backlog holds one commit interval. When it cannot (down,
locked, damaged, slow) rows pile up, and past either limit the backlog sheds: past
``max_rows`` rows, the oldest raw chunks first (the decoded rows and events say more per byte,
and a flood of bytes at a port is what fills it), then the oldest of the rest; rows that have
waited more than ``max_s`` seconds, whatever their table. How long a row has waited is told by
stamps of the recorder's clock, one per table at each ``trim`` (every commit), on the rows
that came since the previous one, so a row costs nothing more than its append. Every shed row is
counted by table, in all and for the current episode (from the first shed row to the next
successful write), which the recorder stores as an event when it can write again, so the
session says where it has a hole.
"""

from __future__ import annotations

import logging
import math
from collections import defaultdict, deque
from dataclasses import dataclass, field
from typing import Any

log = logging.getLogger("deckhand.recorder")
RAW = "raw_chunks"
MAX_BACKLOG_ROWS = 200_000
MAX_BACKLOG_S = 60.0
Row = dict[str, Any]
Tables = dict[str, deque[Row]]


@dataclass(slots=True)
class Episode:
    """Rows shed since the last successful write: how many per table, and when they arrived."""

    rows: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    first_t_s: float = math.inf
    last_t_s: float = -math.inf

    def note(self, table: str, row: Row) -> None:
        self.rows[table] += 1
        t = row["t_s"]
        self.first_t_s = min(self.first_t_s, t)
        self.last_t_s = max(self.last_t_s, t)

    def detail(self) -> dict[str, Any]:
        return {
            "rows": dict(self.rows),
            "total": sum(self.rows.values()),
            "from_t_s": self.first_t_s,
            "to_t_s": self.last_t_s,
        }


class Backlog:
    """Rows per table in arrival order; ``put`` and ``trim`` keep it inside its limits."""

    def __init__(self, max_rows: int = MAX_BACKLOG_ROWS, max_s: float = MAX_BACKLOG_S) -> None:
        if max_rows <= 0 or not max_s > 0:
            raise ValueError("backlog limits must be positive")
        self.max_rows = max_rows
        self.max_s = max_s
        self.tables: Tables = defaultdict(deque)
        #: per table, [stamp, rows] for its oldest rows in order; rows past them are newer
        self._marks: dict[str, deque[list[float]]] = defaultdict(deque)
        self._marked: dict[str, int] = defaultdict(int)
        self._taken: tuple[dict[str, deque[list[float]]], dict[str, int]] | None = None
        self.size = 0
        self.newest_t_s = -math.inf
        self.shed: dict[str, int] = defaultdict(int)
        self.episode: Episode | None = None

    @property
    def total_shed(self) -> int:
        return sum(self.shed.values())

    def put(self, table: str, row: Row) -> None:
        self.tables[table].append(row)
        self.size += 1
        if row["t_s"] > self.newest_t_s:
            self.newest_t_s = row["t_s"]
        if self.size > self.max_rows:
            self._shed_for_rows()

    def take(self) -> Tables:
        """Everything waiting, for one write; the backlog is empty after."""
        batch, self.tables, self.size = self.tables, defaultdict(deque), 0
        self._taken = (self._marks, self._marked)
        self._marks, self._marked = defaultdict(deque), defaultdict(int)
        return batch

    def give_back(self, batch: Tables, now: float) -> None:
        """A batch the database refused goes back in front of what arrived since, in limits."""
        marks, marked = self._taken or ({}, {})
        self._taken = None
        for table, rows in batch.items():
            unmarked = len(rows) - marked.get(table, 0)
            if unmarked:  # put before the last stamp of the batch: stamp them now
                marks.setdefault(table, deque()).append([now, unmarked])
        for table, rows in self.tables.items():
            batch.setdefault(table, deque()).extend(rows)
            marks.setdefault(table, deque()).extend(self._marks.get(table, ()))
        self.tables = defaultdict(deque, batch)
        self._marks = defaultdict(deque, marks)
        self._marked = defaultdict(int, {t: int(sum(m[1] for m in q)) for t, q in marks.items()})
        self.size = sum(len(rows) for rows in batch.values())
        self.trim(now)

    def written(self) -> None:
        """The batch taken last is in the database."""
        self._taken = None

    def trim(self, now: float) -> None:
        """Stamp what came since the last call with ``now`` (the recorder's clock, seconds)
        and shed what is past either limit (the recorder calls this before every write)."""
        horizon = now - self.max_s
        for table, rows in self.tables.items():
            new = len(rows) - self._marked[table]
            if new:
                self._marks[table].append([now, new])
                self._marked[table] += new
            marks = self._marks[table]
            while marks and marks[0][0] < horizon:
                self._drop(table)
        self._shed_for_rows()

    def take_episode(self) -> Episode | None:
        """The shedding episode so far, to be reported with the next write; a new one starts."""
        episode, self.episode = self.episode, None
        return episode

    def restore_episode(self, episode: Episode) -> None:
        """That write failed: the episode goes on (with anything shed meanwhile)."""
        if self.episode is not None:
            for table, n in self.episode.rows.items():
                episode.rows[table] += n
            episode.first_t_s = min(episode.first_t_s, self.episode.first_t_s)
            episode.last_t_s = max(episode.last_t_s, self.episode.last_t_s)
        self.episode = episode

    def _shed_for_rows(self) -> None:
        raw = self.tables.get(RAW)
        while self.size > self.max_rows and raw:
            self._drop(RAW)
        while self.size > self.max_rows:
            table = min(
                (t for t, rows in self.tables.items() if rows),
                key=lambda t: self.tables[t][0]["t_s"],
            )
            self._drop(table)

    def _drop(self, table: str) -> None:
        """Shed the oldest row of ``table``."""
        row = self.tables[table].popleft()
        marks = self._marks.get(table)
        if marks:
            marks[0][1] -= 1
            self._marked[table] -= 1
            if not marks[0][1]:
                marks.popleft()
        self.size -= 1
        self.shed[table] += 1
        if self.episode is None:
            self.episode = Episode()
            log.warning(
                "backlog full, shedding rows (oldest raw chunks first) max_rows=%d max_s=%g "
                "table=%s",
                self.max_rows,
                self.max_s,
                table,
            )
        self.episode.note(table, row)
