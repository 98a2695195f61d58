"""``deckhand replay --session N [--speed X] [--from SECONDS] --out [NAME=]URL``.

Re-sends a session's received bytes with their recorded timing (log time, not wall time) to
links, so the console, a bridge or any tool sees them as live. ``--out URL`` sends every link
of the session to one URL; ``--out NAME=URL`` (repeatable) sends one link, by the name
``deckhand sessions`` shows; links without an output are skipped.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
from typing import Any

from gcs.commands.db import add_db_argument

HELP = "re-send a recorded session's raw bytes with their recorded timing to links"
UP_TIMEOUT_S = 10.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_db_argument(p)
    p.add_argument("--session", type=int, required=True, metavar="N", help="session id")
    p.add_argument("--speed", type=float, default=1.0, metavar="X", help="1 real time, 0 flat out")
    p.add_argument(
        "--from",
        dest="from_s",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="start this far into the session",
    )
    p.add_argument(
        "--out",
        action="append",
        required=True,
        metavar="[NAME=]URL",
        help="where to send: URL for every link, NAME=URL for one (repeatable)",
    )


async def _open_links(outputs: dict[str, str]) -> dict[str, Any]:
    from bridge.links import make_link

    by_url: dict[str, Any] = {}
    for name, url in outputs.items():
        if url not in by_url:
            link = make_link(url, name=f"replay:{name}")
            by_url[url] = link
            await link.open()
    loop = asyncio.get_running_loop()
    deadline = loop.time() + UP_TIMEOUT_S
    while not all(link.is_up for link in by_url.values()):
        if loop.time() > deadline:
            down = [link.url.text for link in by_url.values() if not link.is_up]
            raise OSError(f"output not up after {UP_TIMEOUT_S:g} s: {', '.join(down)}")
        await asyncio.sleep(0.05)
    return {name: by_url[url] for name, url in outputs.items()}


async def _run(args: argparse.Namespace, conn: Any, outputs: dict[str, str], s: Any) -> int:
    from gcs.commands.common import progress
    from gcs.storage.replay import replay
    from gcs.storage.sessions import raw_chunks

    links = await _open_links(outputs)
    t_from = s.started_at_s + args.from_s
    try:
        with progress(f"replaying session {s.id}", s.counts["raw_chunks"]) as bar:
            counts = await replay(
                raw_chunks(conn, s.id, t_from, links=list(links)),
                {name: link.send for name, link in links.items()},
                t_from=t_from,
                speed=args.speed,
                tick=lambda: bar.advance(1),
            )
        await asyncio.sleep(0.05)  # let the transports hand the last bytes to the OS
    finally:
        for link in {id(v): v for v in links.values()}.values():
            await link.close()
    per_link = ", ".join(f"{k} {v}" for k, v in counts.by_link.items()) or "none"
    print(
        f"session {s.id}: {counts.chunks} chunks, {counts.bytes} bytes sent ({per_link}); "
        f"{counts.refused} refused by a busy link",
        file=sys.stderr,
    )
    return 0


def _check(args: argparse.Namespace) -> None:
    """What is wrong with the command line itself (exit 2), before any database is opened."""
    from bridge.links import LinkUrlError, parse_link_url
    from gcs.cli import UsageError

    if not args.speed >= 0:
        raise UsageError(f"--speed must be 0 (flat out) or positive, got {args.speed:g}")
    if not args.from_s >= 0:
        raise UsageError(f"--from must not be negative, got {args.from_s:g}")
    for value in args.out:
        _name, sep, url = value.partition("=")
        try:
            parse_link_url(url if sep else value, None)
        except LinkUrlError as e:
            raise UsageError(f"--out {value}: {e}") from None


def _past_the_end(args: argparse.Namespace, s: Any) -> str | None:
    """--from beyond the session's last byte: nothing would be sent (a failure, exit 1)."""
    span_s = max(s.duration_s, (s.last_t_s or s.started_at_s) - s.started_at_s)
    if args.from_s > 0 and args.from_s >= span_s:
        return (
            f"--from {args.from_s:g} is past the end of session {s.id}, "
            f"which lasts {span_s:.1f} s: nothing to send"
        )
    return None


def run(args: argparse.Namespace) -> int:
    from sqlalchemy import exc

    from bridge.links import LinkUrlError
    from gcs.commands.common import error
    from gcs.storage.db import StorageError, describe_error, open_database
    from gcs.storage.replay import ReplayError, parse_outputs
    from gcs.storage.sessions import summary

    _check(args)
    try:
        engine = open_database(args.db, read_only=True)
    except StorageError as e:
        return error("replay", str(e))
    try:
        with engine.connect() as conn:
            s = summary(conn, args.session)
            outputs = parse_outputs(args.out, [ln.name for ln in s.links])
            past = _past_the_end(args, s)
            if past is not None:
                return error("replay", past)
            return asyncio.run(_run(args, conn, outputs, s))
    except (StorageError, ReplayError, LinkUrlError) as e:
        return error("replay", str(e))
    except exc.SQLAlchemyError as e:
        return error("replay", describe_error(e))
    except OSError as e:
        return error("replay", str(e).splitlines()[0] if str(e) else type(e).__name__)
    finally:
        engine.dispose()
