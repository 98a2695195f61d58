"""The platform controller on its own: sequence policies, STATUS rate, bad construction."""

from __future__ import annotations

import pytest

from protocol import Decoder, Status, Targets
from sim_vehicle.platform.config import PlatformConfig
from sim_vehicle.platform.controller import ControllerConfig, PlatformController
from sim_vehicle.platform.geometry import PlatformGeometry
from sim_vehicle.platform.world import PlatformSim


def _links(seq_scope: str, seconds: float = 3.0) -> tuple[list[bytes], list[bytes]]:
    cfg = PlatformConfig(controller=ControllerConfig(seq_scope=seq_scope))  # type: ignore[arg-type]
    sim = PlatformSim(cfg)
    heli: list[bytes] = []
    gs: list[bytes] = []
    for k in range(round(seconds / sim.dt_s)):
        for f in sim.step(k * sim.dt_s):
            (heli if f.link == 0 else gs).append(f.data)
    return heli, gs


def _gaps(frames: list[bytes]) -> int:
    d = Decoder()
    for f in frames:
        d.feed(f)
    return d.stats.seq_gaps


def test_per_link_sequence_numbers_leave_no_gaps_on_any_link() -> None:
    heli, gs = _links("link")
    assert _gaps(heli) == _gaps(gs) == 0
    gs_targets = [f for f in gs if f[2] == Targets.msg_id]
    assert len(gs_targets) == len(heli) == 60
    # Same content (payload), each with its own link's seq.
    assert all(a[5:-2] == b[5:-2] for a, b in zip(heli, gs_targets, strict=True))
    assert any(a[3] != b[3] for a, b in zip(heli, gs_targets, strict=True))


def test_sender_sequence_numbers_make_targets_byte_identical() -> None:
    heli, gs = _links("sender")
    gs_targets = [f for f in gs if f[2] == Targets.msg_id]
    assert heli == gs_targets
    assert _gaps(gs) == 0
    statuses = sum(1 for f in gs if f[2] == Status.msg_id)
    assert _gaps(heli) == statuses == 15  # a gap of one for each STATUS sent to the gs


def test_status_goes_out_at_5_hz() -> None:
    c = PlatformController(["gs"], PlatformGeometry().survey_offsets(), (32.0, 118.0))
    sent = [t / 100 for t in range(0, 300) if c.poll(t / 100)]
    assert sent == pytest.approx([0.2 * k for k in range(15)])
    # After a long pause it does not send a burst of stale STATUS.
    assert len([t for t in (10.0, 10.01, 10.1, 10.2) if c.poll(t)]) == 2


def test_bad_roles_and_bad_default_offsets_are_refused() -> None:
    good = PlatformGeometry().survey_offsets()
    with pytest.raises(ValueError, match="heli or gs"):
        PlatformController(["radio"], good, (0.0, 0.0))  # type: ignore[list-item]
    with pytest.raises(ValueError, match="default offsets unusable"):
        PlatformController(["gs"], good[:7], (0.0, 0.0))
