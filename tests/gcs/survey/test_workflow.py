"""The survey workflow against the simulated platform's own controller, on a stepped clock."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from gcs.survey.workflow import SurveyWorkflow, circular_mean_deg
from protocol import Ack, Decoder, Status, Targets
from protocol.geodesy import local_offset
from sim_vehicle.platform import PlatformConfig, PlatformSim

GS = 1  # the simulated platform's ground-station link (roles ("heli", "gs"))


class Bench:
    """A PlatformSim stepped by hand, its ground-station frames decoded into a workflow."""

    def __init__(self, gps: str = "rtk", seed: int = 3) -> None:
        self.sim = PlatformSim(PlatformConfig(gps=gps, seed=seed))
        self.decoder = Decoder()
        self.now = 0.0
        self.wf = SurveyWorkflow(survey_id=7, duration_s=5.0, place_antenna=self.place)
        self.placed: list[int | None] = []

    def place(self, point: int | None) -> None:
        self.placed.append(point)
        self.sim.set_antenna_on(point)
        self.sim.set_motion(False)  # the survey keeps the platform still throughout

    def deliver(self, frames: list[Any]) -> None:
        for f in frames:
            if f.link != GS:
                continue
            for msg in self.decoder.feed(f.data):
                if isinstance(msg, Targets):
                    self.wf.on_targets(msg, self.now)
                elif isinstance(msg, Status):
                    self.wf.on_status(msg, self.now)
                elif isinstance(msg, Ack):
                    self.wf.on_ack(msg, self.now)

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / self.sim.dt_s)):
            self.now += self.sim.dt_s
            self.deliver(self.sim.step(self.now))
            for data in self.wf.outgoing(self.now):
                self.deliver(self.sim.controller.feed(GS, data, self.now))

    def run_until(self, cond: Callable[[], object], limit_s: float = 60.0) -> None:
        t_end = self.now + limit_s
        while not cond():
            assert self.now < t_end, f"not reached within {limit_s} s (step {self.wf.step})"
            self.run(0.05)


def survey(bench: Bench) -> None:
    wf = bench.wf
    bench.run(1.0)
    assert not wf.confirm_still()  # moving at 2 m/s: refused
    bench.sim.set_motion(False)
    bench.run_until(wf.platform_still)
    assert wf.confirm_still()
    for target in range(9):
        assert wf.target == target
        assert wf.start_mark(bench.now)
        bench.run_until(lambda: wf.current is None)
        assert target in wf.marks
    assert wf.step == "review"


def test_survey_recovers_true_offsets_and_platform_uses_them() -> None:
    bench = Bench()
    survey(bench)
    wf = bench.wf
    assert bench.placed == [1, 2, 3, 4, 5, 6, 7, 8, None]
    truth = bench.sim.geometry.survey_offsets()
    assert wf.offsets is not None
    for (f, r), (tf, tr) in zip(wf.offsets, truth, strict=True):
        assert math.hypot(f - tf, r - tr) < 0.02
    assert all(not w for w in wf.warnings.values()), wf.warnings
    assert wf.start_upload(bench.now) == []
    bench.run_until(lambda: wf.step == "done", 10.0)
    assert wf.ack_result == 0 and wf.upload_tries >= 1
    # The platform now computes its points from the uploaded offsets: in motion their shape
    # is the true one (the fix is up to 100 ms old, so compare relative to point 1; the INS
    # bias cancels between survey and use).
    bench.sim.set_motion(True)
    bench.run(3.0)
    targets: list[Targets] = []
    bench.wf.on_targets = lambda msg, now: targets.append(msg)  # type: ignore[method-assign]
    bench.run(0.2)
    true_pts = bench.sim.point_positions()
    got1, want1 = targets[-1].points[0], true_pts[0]
    for got, want in zip(targets[-1].points[1:], true_pts[1:], strict=True):
        gn, ge = local_offset(got1[0], got1[1], got[0], got[1])
        wn, we = local_offset(want1[0], want1[1], want[0], want[1])
        assert math.hypot(gn - wn, ge - we) < 0.03


def test_upload_is_resent_until_acked() -> None:
    bench = Bench()
    survey(bench)
    wf = bench.wf
    wf.resend_s = 0.2
    sent: list[bytes] = []
    wf.start_upload(bench.now)
    # The first two frames are lost on the way; the third is delivered.
    for _ in range(2):
        bench.now += 0.2
        sent += wf.outgoing(bench.now)
    assert len(sent) == 2 and wf.ack_result is None
    bench.run_until(lambda: wf.step == "done", 10.0)
    assert wf.upload_tries == 3


def test_plain_gps_warns_about_fix_and_spread() -> None:
    bench = Bench(gps="gps")
    survey(bench)
    warned = [w for w in bench.wf.warnings.values() if w]
    assert warned and any("RTK" in " ".join(w) for w in warned)
    assert any("spread" in " ".join(w) for w in warned)


def test_out_of_range_offsets_are_not_sent() -> None:
    bench = Bench()
    survey(bench)
    wf = bench.wf
    assert wf.offsets is not None
    wf.offsets = ((1e9, 0.0), *wf.offsets[1:])
    assert wf.start_upload(bench.now)
    assert wf.outgoing(bench.now + 1) == []


def test_circular_mean_wraps() -> None:
    assert circular_mean_deg([179.0, -179.0]) == pytest.approx(-180.0, abs=1e-9)
    assert circular_mean_deg([10.0, 20.0]) == pytest.approx(15.0)
