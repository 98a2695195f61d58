"""Structured logging for the daemon: ``key=value`` lines or JSON objects on stderr.

A record logged with an exception (``log.exception``) carries its traceback: after the line in
the ``key=value`` format, as an ``exc`` field in JSON.
"""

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
        line = f"{head} {record.getMessage()}"
        return f"{line}\n{self.formatException(record.exc_info)}" if record.exc_info else line


class JsonFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        out = {
            "ts": record.created,
            "level": record.levelname.lower(),
            "logger": record.name,
            "msg": record.getMessage(),
        }
        if record.exc_info:
            out["exc"] = self.formatException(record.exc_info)
        return json.dumps(out)


def setup_logging(level: str, fmt: str = "kv") -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if fmt == "json" else KeyValueFormatter())
    root = logging.getLogger("deckhand")
    root.handlers[:] = [handler]
    root.setLevel(level.upper())
    root.propagate = False
