"""Survey offsets: SURVEY upload and ACK, rejection of bad offsets, survey mode, the script."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pytest

from bridge import clock
from protocol import Ack, Decoder, Message, Status, Survey, Targets, encode
from protocol.geodesy import local_offset
from protocol.messages import ACK_ACCEPTED, ACK_REJECTED, ACK_UNSUPPORTED, MSG_SURVEY, MSG_TARGETS
from protocol.survey import body_offsets, mark_from_fixes
from sim_vehicle.platform.geometry import PlatformGeometry
from sim_vehicle.platform.runner import PlatformRunner, Port
from sim_vehicle.platform.survey_script import SurveyScript
from sim_vehicle.platform.world import PlatformSim

TRUE_OFFSETS = PlatformGeometry().survey_offsets()
NEW_OFFSETS = tuple((f * 0.9 + 0.25, r * 0.95 - 0.1) for f, r in TRUE_OFFSETS)


def _decode(chunks: Sequence[bytes]) -> tuple[list[Message], Decoder]:
    d = Decoder()
    out: list[Message] = []
    for c in chunks:
        out += d.feed(c)
    return out, d


def _offsets_of(t: Targets) -> list[tuple[float, float]]:
    """Each point's body offset from point 1, using the frame's own heading."""
    lat1, lon1 = t.points[0]
    out = []
    for lat, lon in t.points:
        n, e = local_offset(lat1, lon1, lat, lon)
        psi = math.radians(t.heading_deg)
        out.append((n * math.cos(psi) + e * math.sin(psi), -n * math.sin(psi) + e * math.cos(psi)))
    return out


def _shape_error(t: Targets, offsets: Sequence[tuple[float, float]]) -> float:
    f1, r1 = offsets[0]
    got = _offsets_of(t)
    return max(
        math.hypot(g[0] - (f - f1), g[1] - (r - r1)) for g, (f, r) in zip(got, offsets, strict=True)
    )


def _run_with_uploads(
    uploads: list[tuple[float, bytes]], seconds: float
) -> tuple[list[bytes], list[bytes]]:
    heli: list[bytes] = []
    gs: list[bytes] = []

    async def main() -> None:
        runner = PlatformRunner([Port("heli", heli.append), Port("gs", gs.append)])
        loop = __import__("asyncio").get_running_loop()
        for at, data in uploads:
            loop.call_at(at, runner.received, 1, data)
        await runner.run(seconds)

    clock.run(main(), speedup=None)
    return heli, gs


def test_survey_upload_is_acked_and_points_follow_the_new_offsets() -> None:
    upload = encode(Survey(0x1234, NEW_OFFSETS), seq=7)
    heli, gs = _run_with_uploads([(2.0, upload)], 5.0)
    gs_msgs, gs_dec = _decode(gs)
    heli_msgs, heli_dec = _decode(heli)
    acks = [m for m in gs_msgs if isinstance(m, Ack)]
    assert acks == [Ack(MSG_SURVEY, 7, ACK_ACCEPTED, acks[0].seq)]
    assert not any(isinstance(m, Ack | Status) for m in heli_msgs)  # ACK and STATUS: gs only
    assert gs_dec.stats.seq_gaps == heli_dec.stats.seq_gaps == 0
    targets = [m for m in heli_msgs if isinstance(m, Targets)]
    ack_index = gs_msgs.index(acks[0])
    before = [m for m in gs_msgs[:ack_index] if isinstance(m, Targets)]
    after = [m for m in gs_msgs[ack_index:] if isinstance(m, Targets)]
    assert max(_shape_error(t, TRUE_OFFSETS) for t in before) < 0.02
    assert max(_shape_error(t, NEW_OFFSETS) for t in after) < 0.02
    assert len(targets) == len(before) + len(after)  # the same frames on both links
    statuses = [m for m in gs_msgs if isinstance(m, Status)]
    assert statuses[0].survey_id == 0 and not statuses[0].survey_loaded
    assert statuses[-1].survey_id == 0x34 and statuses[-1].survey_loaded


@pytest.mark.parametrize(
    "bad",
    [
        tuple((f, r) if k != 4 else (30.0, 0.0) for k, (f, r) in enumerate(TRUE_OFFSETS)),
        tuple((f, r) if k != 7 else (400.0, -300.0) for k, (f, r) in enumerate(TRUE_OFFSETS)),
        tuple(TRUE_OFFSETS[0] for _ in TRUE_OFFSETS),  # every point marked at the same place
    ],
    ids=["beyond-the-platform", "beyond-int16-reach", "points-coincide"],
)
def test_out_of_range_offsets_get_result_1_and_change_nothing(bad: Any) -> None:
    upload = encode(Survey(99, bad), seq=200)
    heli, gs = _run_with_uploads([(1.0, upload)], 3.0)
    gs_msgs, _ = _decode(gs)
    assert [m.result for m in gs_msgs if isinstance(m, Ack)] == [ACK_REJECTED]
    targets = [m for m in _decode(heli)[0] if isinstance(m, Targets)]
    assert max(_shape_error(t, TRUE_OFFSETS) for t in targets) < 0.02
    last = [m for m in gs_msgs if isinstance(m, Status)][-1]
    assert last.survey_id == 0 and not last.survey_loaded


def test_other_requests_are_unsupported_and_corrupt_ones_unanswered() -> None:
    stray = encode(Targets(((32.0, 118.0),) * 8, 0.0, 0.0, 0.0), seq=3)
    corrupt = bytearray(encode(Survey(5, NEW_OFFSETS), seq=4))
    corrupt[20] ^= 0x10
    # Half a SURVEY, then the rest later: the uplink decoder reassembles it.
    whole = encode(Survey(6, NEW_OFFSETS), seq=5)
    uploads = [(1.0, stray), (1.5, bytes(corrupt)), (2.0, whole[:30]), (2.3, whole[30:])]
    _, gs = _run_with_uploads(uploads, 3.0)
    acks = [m for m in _decode(gs)[0] if isinstance(m, Ack)]
    assert [(a.acked_msg_id, a.acked_seq, a.result) for a in acks] == [
        (MSG_TARGETS, 3, ACK_UNSUPPORTED),
        (MSG_SURVEY, 5, ACK_ACCEPTED),
    ]


Timed = list[tuple[float, Message]]


def _step(sim: PlatformSim, seconds: float, out: Timed, script: SurveyScript | None = None) -> None:
    """Step the simulation; collect the ground-station link's messages with their send times."""
    decoder = Decoder()
    for _ in range(round(seconds / sim.dt_s)):
        t = sim.time_s + sim.dt_s if sim.stepped else 0.0
        if script is not None:
            script.update(sim, t)
        for f in sim.step(t):
            if f.link == 1:
                out += [(f.time_s, m) for m in decoder.feed(f.data)]


def _true_point_latlon(sim: PlatformSim, point: int) -> tuple[float, float]:
    f, r = sim.geometry.points_body()[point - 1]
    return sim.latlon(*sim.car.body_point(f, r))


def _of(msgs: Timed, kind: type[Any]) -> list[Any]:
    return [m for _, m in msgs if isinstance(m, kind)]


def test_survey_mode_moves_the_antenna_fix_to_the_point_and_status_says_so() -> None:
    sim = PlatformSim()
    msgs: Timed = []
    _step(sim, 6.0, msgs)
    assert sim.car.speed_m_s > 1.9
    sim.set_antenna_on(3)
    _step(sim, 6.0, msgs)
    assert sim.standing_still
    msgs.clear()
    _step(sim, 2.0, msgs)
    assert not _of(msgs, Targets)  # the points are not valid with the antenna off its mount
    statuses = _of(msgs, Status)
    assert len(statuses) == 10
    assert all(s.survey_mode and not s.motion_enabled and s.fix_type == 6 for s in statuses)
    lat, lon = _true_point_latlon(sim, 3)
    for s in statuses:
        dn, de = local_offset(lat, lon, s.antenna_lat_deg, s.antenna_lon_deg)
        assert math.hypot(dn, de) < 0.06  # RTK fixed: centimetres
    assert statuses[0].antenna_alt_m == pytest.approx(sim.geometry.deck_alt_m + 0.1, abs=0.1)
    # Back on its mount: motion restarts, TARGETS come back.
    sim.set_antenna_on(None)
    msgs.clear()
    _step(sim, 3.0, msgs)
    assert len(_of(msgs, Targets)) == 60
    last = _of(msgs, Status)[-1]
    assert last.motion_enabled and not last.survey_mode
    assert sim.car.speed_m_s > 1.0


def test_antenna_point_must_be_1_to_8() -> None:
    sim = PlatformSim()
    with pytest.raises(ValueError, match=r"1\.\.8"):
        sim.set_antenna_on(9)
    assert sim.antenna_on is None and sim.motion_enabled


def test_motion_api_stops_and_restarts_the_car_with_the_antenna_on_its_mount() -> None:
    sim = PlatformSim()
    msgs: Timed = []
    _step(sim, 5.0, msgs)
    sim.set_motion(False)
    _step(sim, 3.0, msgs)
    assert sim.standing_still
    msgs.clear()
    _step(sim, 1.0, msgs)
    assert len(_of(msgs, Targets)) == 20  # still on its mount: TARGETS flow
    assert all(not s.motion_enabled and not s.survey_mode for s in _of(msgs, Status))
    sim.set_motion(True)
    _step(sim, 2.0, msgs)
    assert sim.car.speed_m_s > 1.0


def test_scripted_survey_recovers_the_true_offsets_with_the_survey_maths() -> None:
    sim = PlatformSim()
    script = SurveyScript(dwell_s=2.0, start_s=3.0)
    msgs: Timed = []
    _step(sim, 30.0, msgs, script)
    assert script.done
    names = [s for _, s in script.log]
    places = ["reference"] + [f"point {k}" for k in range(1, 9)]
    assert names == ["stopping", *places, "done"]
    span = {s: (t, script.log[i + 1][0]) for i, (t, s) in enumerate(script.log[:-1])}

    def during(place: str, kind: type[Any]) -> list[Any]:
        a, b = span[place]
        return [m for t, m in msgs if a + 0.3 <= t < b and isinstance(m, kind)]

    reference = mark_from_fixes(
        [(s.antenna_lat_deg, s.antenna_lon_deg) for s in during("reference", Status)]
    )
    heading0 = sum(t.heading_deg for t in during("reference", Targets)) / len(
        during("reference", Targets)
    )
    points = [
        mark_from_fixes([(s.antenna_lat_deg, s.antenna_lon_deg) for s in during(p, Status)])
        for p in places[1:]
    ]
    assert all(s.survey_mode for p in places[1:] for s in during(p, Status))
    got = body_offsets(reference, heading0, points)
    for (f, r), (tf, tr) in zip(got, TRUE_OFFSETS, strict=True):
        assert math.hypot(f - tf, r - tr) < 0.05  # RTK noise, INS heading noise and bias
    _step(sim, 3.0, msgs)
    assert sim.car.speed_m_s > 1.0  # the car drives on after the survey
