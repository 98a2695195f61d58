"""Structured logging for the daemon: ``key=value`` lines or JSON objects on stderr."""

from __future__ import annotations

import json
import logging
import sys
import time


class KeyValueFormatter(logging.Formatter):
    """``ts=2026-12-13T03:05:00.123Z level=info logger=deckhand.log msg...`` (msg is key=value)."""

    def format(self, record: logging.LogRecord) -> str:
        ts = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created))
        ms = int(record.msecs)
        head = f"ts={ts}.{ms:03d}Z level={record.levelname.lower()} logger={record.name}"
        return f"{head} {record.getMessage()}"


class JsonFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return json.dumps(
            {
                "ts": record.created,
                "level": record.levelname.lower(),
                "logger": record.name,
                "msg": record.getMessage(),
            }
        )


def setup_logging(level: str, fmt: str = "kv") -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if fmt == "json" else KeyValueFormatter())
    root = logging.getLogger("deckhand")
    root.handlers[:] = [handler]
    root.setLevel(level.upper())
    root.propagate = False
