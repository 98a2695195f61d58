"""The recorder's backlog on its own (sans-IO: the clock is passed in): limits, order, counts."""

from __future__ import annotations

import pytest

from gcs.storage.backlog import Backlog


def row(t_s: float, k: int = 0) -> dict[str, float]:
    return {"t_s": t_s, "k": k}


def contents(b: Backlog) -> dict[str, list[float]]:
    return {table: [r["t_s"] for r in rows] for table, rows in b.tables.items() if rows}


def test_past_the_row_limit_raw_chunks_go_first_then_the_oldest_of_the_rest() -> None:
    b = Backlog(max_rows=10, max_s=60.0)
    for k in range(6):
        b.put("raw_chunks", row(100.0 + k))
        b.put("targets", row(100.0 + k))
    assert b.size == 10 and b.shed == {"raw_chunks": 2}
    assert contents(b)["raw_chunks"] == [102.0, 103.0, 104.0, 105.0]
    for k in range(6, 12):
        b.put("targets", row(100.0 + k))
        b.put("events", row(100.5 + k))
    # the 4 raw chunks left go first; then the oldest decoded rows, whatever their table
    assert b.size == 10
    assert b.shed == {"raw_chunks": 6, "targets": 7, "events": 1}
    assert contents(b) == {
        "targets": [107.0, 108.0, 109.0, 110.0, 111.0],
        "events": [107.5, 108.5, 109.5, 110.5, 111.5],
    }
    assert b.total_shed == 14
    episode = b.take_episode()
    assert episode is not None and b.episode is None
    assert episode.detail() == {
        "rows": {"raw_chunks": 6, "targets": 7, "events": 1},
        "total": 14,
        "from_t_s": 100.0,
        "to_t_s": 106.5,
    }


def test_rows_that_waited_longer_than_the_limit_are_shed_in_every_table() -> None:
    b = Backlog(max_rows=1000, max_s=60.0)
    b.put("raw_chunks", row(1.0))
    b.put("targets", row(1.0))
    b.trim(now=10.0)  # stamps them: waiting since 10 s
    b.put("raw_chunks", row(2.0))
    b.put("events", row(2.0))
    b.trim(now=50.0)
    assert b.total_shed == 0
    b.trim(now=70.5)  # the first two waited 60.5 s
    assert b.shed == {"raw_chunks": 1, "targets": 1}
    assert contents(b) == {"raw_chunks": [2.0], "events": [2.0]}
    b.trim(now=110.5)
    assert b.size == 0 and b.total_shed == 4


def test_a_refused_batch_goes_back_in_front_keeping_its_waiting_time() -> None:
    b = Backlog(max_rows=1000, max_s=60.0)
    b.put("targets", row(1.0))
    b.trim(now=0.0)
    batch = b.take()  # a write starts...
    b.put("targets", row(2.0))  # ...rows keep coming while it runs
    b.give_back(batch, now=30.0)  # and it fails
    assert contents(b) == {"targets": [1.0, 2.0]} and b.size == 2
    b.trim(now=61.0)  # the first row has waited since 0 s, the second since 30 s
    assert contents(b) == {"targets": [2.0]} and b.shed == {"targets": 1}


def test_an_episode_goes_on_when_its_report_could_not_be_written() -> None:
    b = Backlog(max_rows=1, max_s=60.0)
    b.put("raw_chunks", row(1.0))
    b.put("raw_chunks", row(2.0))
    episode = b.take_episode()
    assert episode is not None
    b.put("targets", row(3.0))  # sheds the raw chunk at 2.0: a second episode begins
    b.restore_episode(episode)  # the write that carried the first one's report failed
    assert b.episode is episode
    assert episode.detail()["rows"] == {"raw_chunks": 2} and episode.last_t_s == 2.0


@pytest.mark.parametrize("limits", [(0, 60.0), (10, 0.0), (10, float("nan"))])
def test_limits_must_be_positive(limits: tuple[int, float]) -> None:
    with pytest.raises(ValueError):
        Backlog(*limits)
