"""``deckhand survey``: saved surveys listed, exported, imported, uploaded; the guided survey.

    deckhand survey --list [--db URL]
    deckhand survey --export ID|latest --out FILE [--db URL]
    deckhand survey --import FILE [--db URL]
    deckhand survey --upload [ID|latest] --platform URL [--timeout S] [--db URL]
    deckhand survey --guided --platform URL [--duration S] [--db URL]

Everything goes through the survey service (``gcs.survey.service``), as the console's survey
screen does. A survey's id is its saved version (``--list``); FILE is CSV (``point,forward_m,
right_m``, points 1 to 8) or a JSON list of objects with those keys, by its extension. An
imported file is checked whole first (eight points 1 to 8, finite, within the SURVEY field and
the TARGETS reach): a bad one is a one-line error, exit status 2, and nothing is written.
``--upload`` sends SURVEY on the platform link, re-sent every second until the platform ACKs
it (or its STATUS shows it loaded); a platform that never answers within ``--timeout`` is one
line and exit status 1. ``--guided`` runs the console's guided survey without a screen: Enter
at each step, progress lines, the spread and RTK warnings, then save and upload.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import sys
from typing import TYPE_CHECKING

from gcs.cli import UsageError
from gcs.commands.db import add_db_argument

if TYPE_CHECKING:
    from sqlalchemy import Engine

    from gcs.storage.surveys import SavedSurvey
    from gcs.survey.service import SurveyService

HELP = "saved surveys: list, export or import offsets (CSV/JSON), upload to the platform, guided"


def add_arguments(p: argparse.ArgumentParser) -> None:
    what = p.add_mutually_exclusive_group()
    what.add_argument("--list", action="store_true", help="the saved surveys")
    what.add_argument("--export", metavar="ID|latest", help="write a saved survey's offsets")
    what.add_argument(
        "--import", dest="import_file", metavar="FILE", help="save offsets from a CSV/JSON file"
    )
    what.add_argument(
        "--upload", nargs="?", const="latest", metavar="ID|latest",
        help="send a saved survey (default the newest) to the platform until it ACKs",
    )  # fmt: skip
    what.add_argument(
        "--guided", action="store_true", help="the guided survey on the platform link, headless"
    )
    p.add_argument("--out", metavar="FILE", help="with --export: the .csv or .json to write")
    p.add_argument("--platform", metavar="URL", help="the platform link (--upload, --guided)")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                   help="--upload: give up after S seconds without an ACK (10)")  # fmt: skip
    p.add_argument("--duration", type=float, default=10.0, metavar="S",
                   help="--guided: seconds of fixes averaged at each mark (10)")  # fmt: skip
    add_db_argument(p)


def run(args: argparse.Namespace) -> int:
    from gcs.commands.common import error
    from gcs.survey.files import OffsetsFileError, file_format, read_offsets

    offsets = None
    if not (args.list or args.guided or args.export or args.import_file or args.upload):
        raise UsageError("give one of --list, --export ID, --import FILE, --upload, --guided")
    if args.export is not None:
        if not args.out:
            raise UsageError("--export needs --out FILE")
        try:
            file_format(args.out)
        except OffsetsFileError as e:
            raise UsageError(str(e)) from None
    if args.import_file is not None:
        try:
            offsets = read_offsets(args.import_file)  # checked before the database is opened
        except OffsetsFileError as e:
            raise UsageError(str(e)) from None
    if (args.upload is not None or args.guided) and not args.platform:
        raise UsageError(f"{'--guided' if args.guided else '--upload'} needs --platform URL")
    if not args.timeout > 0 or not args.duration > 0:
        raise UsageError("--timeout and --duration must be positive")
    engine = _open(args.db, read_only=bool(args.list or args.export))
    if isinstance(engine, int):
        return engine
    try:
        if args.list:
            return _list(engine)
        if args.export is not None:
            return _export(engine, args.export, args.out)
        if offsets is not None:
            return _import(engine, offsets, args.import_file)
        if args.guided:
            from gcs.survey.headless import run_guided

            return asyncio.run(run_guided(engine, args.platform, args.duration))
        return asyncio.run(_upload(engine, args.upload, args.platform, args.timeout))
    except _DbError as e:
        return error("survey", str(e))
    finally:
        engine.dispose()


class _DbError(Exception):
    pass


def _open(db: str | None, read_only: bool) -> Engine | int:
    from gcs.commands.common import error
    from gcs.storage.db import StorageError, open_database

    try:
        return open_database(db, read_only=read_only)
    except StorageError as e:
        return error("survey", str(e))


def _service(engine: Engine) -> SurveyService:
    from bridge.station.station import Station
    from gcs.survey.service import SurveyService

    return SurveyService(Station(), engine)


def _when(t_s: float) -> str:
    return dt.datetime.fromtimestamp(t_s, dt.UTC).strftime("%Y-%m-%d %H:%M:%S")


def _upload_state(s: SavedSurvey) -> str:
    if s.ack_result is not None:
        return "acked" if s.ack_result == 0 else f"rejected ({s.ack_result})"
    return "sent" if s.uploaded_at_s is not None else "-"


def _list(engine: Engine) -> int:
    saved = _service(engine).saved()
    print(f"{'id':>4}  {'saved (UTC)':19}  {'survey id':>9}  {'points':>6}  {'upload':10}  source")
    for s in saved:
        print(
            f"{s.version:>4}  {_when(s.created_at_s)}  {s.survey_id:>9}  {len(s.offsets):>6}  "
            f"{_upload_state(s):10}  {s.source}"
        )
    return 0


def _find(engine: Engine, which: str) -> SavedSurvey:
    service = _service(engine)
    if which == "latest":
        found = service.latest()
        if found is None:
            raise UsageError("no survey saved yet (deckhand survey --import FILE saves one)")
        return found
    try:
        version = int(which)
    except ValueError:
        raise UsageError(
            f"a survey is named by its id (see --list) or latest, not {which!r}"
        ) from None
    found = service.load(version)
    if found is None:
        raise UsageError(f"no survey with id {version} (see deckhand survey --list)")
    return found


def _export(engine: Engine, which: str, out: str) -> int:
    from gcs.commands.common import error
    from gcs.survey.files import write_offsets

    saved = _find(engine, which)
    try:
        write_offsets(out, saved.offsets)
    except OSError as e:
        return error("survey", f"cannot write {out}: {e.strerror}")
    print(f"survey {saved.version} (survey id {saved.survey_id}): 8 points written to {out}")
    return 0


def _import(engine: Engine, offsets: tuple[tuple[float, float], ...], path: str) -> int:
    import os

    from sqlalchemy import exc

    from gcs.storage.db import describe_error

    try:
        saved = _service(engine).import_offsets(offsets, f"imported from {os.path.basename(path)}")
    except exc.SQLAlchemyError as e:
        raise _DbError(f"nothing saved: {describe_error(e)}") from None
    print(f"survey {saved.version} saved (survey id {saved.survey_id}) from {path}")
    return 0


async def _upload(engine: Engine, which: str, url: str, timeout_s: float) -> int:
    from bridge.links import LinkOpenError, LinkUrlError
    from gcs.commands.common import error
    from gcs.survey.headless import on_platform
    from protocol import Survey

    saved = _find(engine, which)
    try:
        async with on_platform(engine, url) as service:
            up = service.upload(Survey(saved.survey_id, saved.offsets), version=saved.version)
            accepted = await service.wait(up, timeout_s)
    except LinkUrlError as e:
        raise UsageError(str(e)) from None
    except LinkOpenError as e:
        return error("survey", str(e))
    if accepted:
        how = "ACK" if up.ack_result is not None else "STATUS shows it loaded"
        print(f"survey {saved.version} (survey id {saved.survey_id}) uploaded: {how}, "
              f"{up.tries} tr{'y' if up.tries == 1 else 'ies'}")  # fmt: skip
        return 0
    if up.ack_result is not None:
        return error("survey", f"the platform rejected survey {saved.version} "
                     f"(ACK result {up.ack_result})")  # fmt: skip
    sys.stderr.flush()
    return error(
        "survey",
        f"the platform did not acknowledge survey {saved.version} within {timeout_s:g} s "
        f"({up.tries} tries sent on {url})",
    )
