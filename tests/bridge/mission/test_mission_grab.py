"""Grabs and releases: retries, skipping after the last retry, drops, silent grippers."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from bridge.mission import Gripper, Phase

Factory = Callable[..., Any]


def _run(w: Any) -> None:
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=900)


def test_failed_grab_is_retried(world_factory: Factory) -> None:
    w = world_factory()
    w.heli.grab_failures = 1
    _run(w)
    rep = w.mission.report
    assert rep.delivered == [1, 2, 3, 4] and rep.grab_attempts == 5
    assert w.names("alarm") == ["grab failed"]
    # the retry climbs back and realigns before descending again
    after = [r.name for r in w.records if r.kind == "state"]
    i = after.index("grab")
    assert after[i + 1 : i + 4] == ["align", "descend", "grab"]


def test_bucket_skipped_after_the_last_retry(world_factory: Factory) -> None:
    w = world_factory(grab_retries=2)
    w.heli.grab_failures = 3
    _run(w)
    rep = w.mission.report
    assert rep.skipped == [1] and rep.delivered == [2, 3, 4]
    assert rep.grab_attempts == 3 + 3
    assert w.names("alarm") == ["grab failed", "grab failed", "bucket skipped"]
    skipped = next(r for r in w.records if r.name == "bucket skipped")
    assert "bucket 1 after 3 failed grabs" in skipped.detail


def test_zero_retries(world_factory: Factory) -> None:
    w = world_factory(grab_retries=0)
    w.heli.grab_failures = 1
    _run(w)
    assert w.mission.report.skipped == [1] and w.mission.report.grab_attempts == 4


def test_dropped_bucket_is_reported(world_factory: Factory) -> None:
    w = world_factory()
    w.heli.release_failures = 1
    _run(w)
    rep = w.mission.report
    assert rep.dropped == [1] and rep.delivered == [2, 3, 4]
    assert "release failed" in w.names("alarm")


def test_silent_gripper_times_out_and_retries(world_factory: Factory) -> None:
    w = world_factory(gripper_timeout_s=2.0)
    w.heli.silent_gripper = 1
    _run(w)
    rep = w.mission.report
    assert rep.delivered == [1, 2, 3, 4] and rep.grab_attempts == 5
    failed = next(r for r in w.records if r.name == "grab failed")
    assert "no gripper report" in failed.detail


def test_ack_can_confirm_when_configured(world_factory: Factory) -> None:
    w = world_factory(gripper_ack_confirms=True)
    w.heli.silent_gripper = 8
    _run(w)
    assert w.mission.report.delivered == [1, 2, 3, 4]
    assert sum(isinstance(c, Gripper) for c in w.commands) == 8


def test_tracking_error_near_the_deck_on_a_turning_platform(world_factory: Factory) -> None:
    """While descending, grabbing or releasing, the hook stays over the true point."""
    w = world_factory(turn_deg_s=3.0)
    errors: list[float] = []

    def done(w: Any) -> bool:
        m = w.mission
        if m.phase in (Phase.DESCEND, Phase.GRAB, Phase.RELEASE) and m.leg is not None:
            errors.append(w.hook_error(m.leg.point)[0])
        return bool(m.phase is Phase.DONE)

    w.operator("start")
    w.run(done, max_s=900)
    assert len(errors) > 500
    assert max(errors) < 0.05
