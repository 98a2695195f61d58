"""The survey screen driven by keys over the demo on the virtual clock, to an upload the
simulated platform ACKs and uses."""

from __future__ import annotations

import math
import statistics
from collections import deque
from typing import Any

import pytest
from console_run import apart_m, run_console, until
from textual.pilot import Pilot

from gcs.console.app import DeckhandConsole
from gcs.demo.run import DemoContext
from protocol import Decoder, Status, Survey, Targets
from protocol.survey import Mark

pytestmark = pytest.mark.timeout(120)


def test_survey_by_keys_is_uploaded_acked_and_the_platform_computes_the_true_points() -> None:
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        sim = ctx.system.platform.sim
        sv = app.backend.survey  # type: ignore[attr-defined]
        wf = sv.workflow
        new_id = wf.survey_id

        truth: deque[tuple[tuple[float, float], ...]] = deque(maxlen=40)  # the last 2 s

        def watch(msg: object, t: float) -> None:
            truth.append(sim.point_positions())
            if isinstance(msg, Status):
                seen["status_id"] = msg.survey_id
            if isinstance(msg, Targets) and seen.get("status_id") == new_id and wf.step == "done":
                # The frame tells where the points were at its fix, a little while ago.
                worst = min(max(map(apart_m, msg.points, then)) for then in truth)
                seen.setdefault("errors", []).append(worst)

        app.backend.add_listener(watch)  # type: ignore[attr-defined]
        await keys.press("s")
        await until(ctx, app, wf.platform_still)
        await keys.press("enter")  # the platform is still
        for _ in range(9):  # the reference, then the eight points
            await keys.press("enter")
            await until(ctx, app, lambda: wf.current is None)
        assert wf.step == "review" and wf.offsets is not None
        await keys.press("w")
        await keys.press("u")
        await until(ctx, app, lambda: wf.step == "done")
        await until(ctx, app, lambda: len(seen.get("errors", ())) >= 40)
        survey = ctx.system.pilot.survey
        assert survey is not None
        seen["offsets"] = survey.offsets
        seen["true_offsets"] = ctx.system.platform_cfg.geometry.survey_offsets()
        seen["saved"] = sv.saved_version
        seen["bias_deg"] = ctx.system.platform_cfg.ins_bias_deg
        await keys.press("escape")

    run_console(script)
    assert seen["status_id"] == 2 and seen["saved"] is None  # no database in this run
    # What matters on the deck: the points the platform computes from the uploaded offsets
    # (with its own biased INS heading) against the simulator's true points at the frame's
    # fix (the best match among the last 2 s of truth, sampled at 20 Hz: at 2 m/s that match
    # alone is off by up to 2.5 cm, hence 3 cm here).
    errors = seen["errors"]
    assert statistics.median(errors) < 0.03, f"median {statistics.median(errors):.3f} m"
    # The offsets are measured in the body frame of the INS's heading, which is biased by
    # ins_bias_deg (0.15 deg: 1.6 cm at 6 m); with the true offsets turned by that bias the
    # literal check holds within 2 cm at RTK-grade noise.
    bias = math.radians(seen["bias_deg"])
    expected = [
        (f * math.cos(bias) + r * math.sin(bias), -f * math.sin(bias) + r * math.cos(bias))
        for f, r in seen["true_offsets"]
    ]
    worst_offset_m = max(
        math.hypot(f - tf, r - tr)
        for (f, r), (tf, tr) in zip(seen["offsets"], expected, strict=True)
    )
    assert worst_offset_m < 0.02, f"worst offset {worst_offset_m:.3f} m"
    unturned_m = max(
        math.hypot(f - tf, r - tr)
        for (f, r), (tf, tr) in zip(seen["offsets"], seen["true_offsets"], strict=True)
    )
    assert worst_offset_m < unturned_m  # the bias is really there, and turned the right way


def test_an_upload_goes_on_being_resent_after_the_survey_screen_closes() -> None:
    from gcs.console.screens.survey import SurveyScreen

    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext, app: DeckhandConsole, keys: Pilot[int]) -> None:
        system = ctx.system
        sv = app.backend.survey  # type: ignore[attr-defined]
        wf = sv.workflow
        link = system._platform_link  # the simulated platform's end of the platform link
        assert link is not None
        heard = link.on_data
        lost: list[int] = []
        decoder = Decoder()

        def radio(data: bytes, now: float) -> None:  # the uplink loses the new SURVEY 4 times
            ours = [m for m in decoder.feed(data) if isinstance(m, Survey)]
            if ours and ours[0].survey_id == wf.survey_id and len(lost) < 4:
                lost.append(ours[0].seq)
                return
            assert heard is not None
            heard(data, now)

        link.on_data = radio
        await keys.press("s")
        await until(ctx, app, lambda: isinstance(app.screen, SurveyScreen))
        # The review with offsets already measured (the marking is the other test's).
        wf.offsets = tuple(system.platform_cfg.geometry.survey_offsets())
        wf.marks = {i: Mark(0.0, 0.0, 0.01, 50) for i in range(9)}
        wf.heading0_deg, wf.step = 0.0, "review"
        await keys.press("u")
        await until(ctx, app, lambda: wf.upload_tries >= 1)
        await keys.press("escape")  # the operator leaves while the first try is lost
        seen["left_after"] = wf.upload_tries
        seen["screen_closed"] = not isinstance(app.screen, SurveyScreen)
        await until(ctx, app, lambda: wf.step == "done", 60)
        seen["tries"] = wf.upload_tries
        seen["lost"] = len(lost)
        seen["controller_id"] = system.platform.sim.controller.survey_id
        seen["pilot_id"] = system.pilot.survey.survey_id if system.pilot.survey else None
        seen["new_id"] = wf.survey_id

    run_console(script)
    assert seen["screen_closed"] and seen["left_after"] == 1
    assert seen["lost"] == 4 and seen["tries"] == 5  # four lost, re-sent with no screen open
    assert seen["controller_id"] == seen["new_id"] == seen["pilot_id"] == 2
