"""The guided survey without a screen (``deckhand survey --guided``): the console's workflow,
driven by Enter on the terminal, told in progress lines.

``guided_survey(service, ask, say)`` walks a ``SurveyService.guided()`` workflow: it waits for
the platform to stand still, asks for Enter before each of the nine marks (the reference, then
points 1 to 8), says the averaging's progress and each mark's spread with its warnings (not RTK
fixed throughout, spread over 3 cm), prints the offsets, saves them and uploads them, until the
platform's STATUS reports the new survey id. ``ask`` returns the operator's line (None at the
end of input); ``say`` prints one line. Time is the station's clock.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import TYPE_CHECKING

from gcs.survey.service import NoDatabase, SurveyService
from gcs.survey.workflow import SurveyWorkflow

if TYPE_CHECKING:
    from sqlalchemy import Engine

Ask = Callable[[str], Awaitable[str | None]]
Say = Callable[[str], None]
POLL_S = 0.1
STILL_WAIT_S = 30.0


class SurveyAborted(Exception):
    """The guided survey could not go on (one line)."""


async def wait_until(service: SurveyService, cond: Callable[[], bool], max_s: float) -> None:
    end = service.now() + max_s
    while not cond():
        if service.now() > end:
            raise SurveyAborted(f"gave up after {max_s:g} s")
        await asyncio.sleep(POLL_S)


async def guided_survey(
    service: SurveyService,
    ask: Ask,
    say: Say,
    *,
    duration_s: float = 10.0,
    place_antenna: Callable[[int | None], None] | None = None,
    upload_timeout_s: float = 30.0,
) -> int:
    """Run one guided survey to its upload; returns the saved version (raises SurveyAborted)."""
    wf = service.guided(place_antenna=place_antenna, duration_s=duration_s)
    refused = service.refusal()
    if refused is not None:
        raise SurveyAborted(refused)
    say(f"survey {wf.survey_id}: {wf.message}")
    try:
        await wait_until(service, wf.platform_still, STILL_WAIT_S)
    except SurveyAborted:
        why = (
            "no TARGETS from the platform" if wf.speed_m_s is None
            else "the platform did not stand still"
        )  # fmt: skip
        raise SurveyAborted(f"{why} within {STILL_WAIT_S:g} s") from None
    if not wf.confirm_still():
        raise SurveyAborted(wf.message)
    for _ in range(9):
        await _mark(service, wf, ask, say)
    assert wf.offsets is not None
    for k, (f, r) in enumerate(wf.offsets, start=1):
        say(f"point {k}: forward {f:+.3f} m, right {r:+.3f} m")
    try:
        saved = service.save_workflow(wf)
    except NoDatabase:
        raise SurveyAborted("no database: the survey was not saved") from None
    say(f"survey {wf.survey_id} saved as version {saved.version}")
    problems = wf.start_upload(service.now())
    if problems:
        raise SurveyAborted("not uploaded: " + "; ".join(problems))
    await wait_until(service, lambda: wf.step == "done" or _rejected(wf), upload_timeout_s)
    if wf.step != "done":
        raise SurveyAborted(wf.message)
    say(wf.message)
    return saved.version


def _rejected(wf: SurveyWorkflow) -> bool:
    return wf.ack_result is not None and wf.ack_result != 0


async def _mark(service: SurveyService, wf: SurveyWorkflow, ask: Ask, say: Say) -> None:
    target = wf.target
    if await ask(f"{wf.message} ") is None:
        raise SurveyAborted("input ended: the survey was not finished")
    if not wf.start_mark(service.now()):
        raise SurveyAborted(wf.message)
    said = -1
    while wf.current is not None:
        pct = int(wf.progress(service.now()) * 100) // 10 * 10
        if pct > said:
            said = pct
            say(f"  averaging: {pct} %")
        await asyncio.sleep(POLL_S)
    name = "reference" if target == 0 else f"point {target}"
    mark = wf.marks[target or 0]
    say(f"{name}: spread {mark.spread_m * 100:.1f} cm over {mark.n_fixes} fixes")
    for warning in wf.warnings.get(target or 0, []):
        say(f"  warning: {name}: {warning}")


async def run_guided(engine: Engine, url: str, duration_s: float) -> int:
    """``deckhand survey --guided``: the station on ``url``, the operator on the terminal."""
    from bridge.links import LinkOpenError, LinkUrlError
    from gcs.cli import UsageError
    from gcs.commands.common import error

    loop = asyncio.get_running_loop()

    async def ask(prompt: str) -> str | None:
        print(prompt, end="", flush=True)
        line = await loop.run_in_executor(None, sys.stdin.readline)
        return line if line else None

    try:
        async with on_platform(engine, url) as service:
            await guided_survey(service, ask, lambda line: print(line, flush=True),
                                duration_s=duration_s)  # fmt: skip
    except LinkUrlError as e:
        raise UsageError(str(e)) from None
    except LinkOpenError as e:
        return error("survey", str(e))
    except SurveyAborted as e:
        return error("survey", str(e))
    return 0


@contextlib.asynccontextmanager
async def on_platform(engine: Engine, url: str) -> AsyncIterator[SurveyService]:
    """A survey service on a station with one platform link at ``url``, for the commands that
    talk to the platform alone (``deckhand survey --upload``, ``--guided``); closed on exit.

    Raises ``LinkUrlError`` for a bad URL and ``LinkOpenError`` when the link cannot open.
    """
    from bridge.station.link_spec import LinkSpec
    from bridge.station.station import Station

    station = Station([LinkSpec("platform", url, "platform")], silence_s=None)
    await station.start()
    service = SurveyService(station, engine, "platform")
    service.start()
    try:
        yield service
    finally:
        await service.stop()
        await station.stop()
