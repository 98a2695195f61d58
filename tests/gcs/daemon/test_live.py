"""The daemon's pure parts: the silence watch and the structured log formats."""

from __future__ import annotations

import io
import json
import logging
from collections.abc import Iterator

import pytest

from gcs.live_recording import SilenceWatch
from gcs.logsetup import setup_logging


def test_a_silence_is_reported_once_and_its_gap_measured() -> None:
    watch = SilenceWatch(silence_s=1.0)
    assert watch.seen("p", 10.0) is None
    assert watch.check(10.5) == []
    assert watch.check(11.0) == [("p", 10.0)]
    assert watch.check(12.0) == []  # still silent: not reported again
    assert watch.seen("p", 15.5) == 5.5
    assert watch.seen("p", 15.6) is None and watch.check(16.0) == []


@pytest.fixture
def restore_logging() -> Iterator[None]:
    """setup_logging changes the process-wide 'deckhand' logger: put it back afterwards."""
    root = logging.getLogger("deckhand")
    saved = (root.handlers[:], root.level, root.propagate)
    yield
    root.handlers[:], root.level, root.propagate = saved[0], saved[1], saved[2]


def _capture(fmt: str) -> str:
    setup_logging("info", fmt)
    root = logging.getLogger("deckhand")
    buf = io.StringIO()
    handler = root.handlers[0]
    assert isinstance(handler, logging.StreamHandler)
    handler.setStream(buf)
    logging.getLogger("deckhand.log").info("status session=%d rows=%d", 3, 120)
    logging.getLogger("deckhand.log").debug("not shown at info")
    return buf.getvalue()


def test_log_lines_are_key_value_or_json(restore_logging: None) -> None:
    kv = _capture("kv").strip()
    assert kv.startswith("ts=") and kv.endswith(
        "level=info logger=deckhand.log status session=3 rows=120"
    )
    assert "\n" not in kv
    obj = json.loads(_capture("json"))
    assert obj["level"] == "info" and obj["msg"] == "status session=3 rows=120"
    assert obj["logger"] == "deckhand.log" and isinstance(obj["ts"], float)


@pytest.mark.parametrize(
    ("kind", "detail", "level"),
    [
        ("invalid", "TARGETS seq 3: points[1].lat is inf (not finite)", logging.WARNING),
        ("error", "bind failed", logging.WARNING),
        ("down", "closed", logging.INFO),
        ("up", "", logging.INFO),
    ],
)
def test_refused_input_is_logged_as_a_warning(
    caplog: pytest.LogCaptureFixture, kind: str, detail: str, level: int
) -> None:
    from bridge.links.events import LinkEvent
    from gcs.live_recording import _note

    with caplog.at_level(logging.INFO, logger="deckhand"):
        _note(None, LinkEvent("platform", 1.0, kind, detail), float)  # type: ignore[arg-type]
    (record,) = caplog.records
    assert record.levelno == level and f"kind={kind}" in record.getMessage()
