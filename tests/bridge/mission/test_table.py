"""The transition table walked as data: every row leads somewhere that exists, every phase is
reachable from IDLE, the final phases have no way out, and an unexpected trigger is noted."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from bridge.mission import Mission, MissionConfig, OperatorAction, Phase, Record
from bridge.mission.phases import FINAL_PHASES, LEG_PHASES
from bridge.mission.phases.hold import REAPPROACH
from bridge.mission.table import ENTRY, TICK, build_table, fire
from bridge.mission.triggers import Transition, Trigger

Factory = Callable[..., Any]
Table = dict[tuple[Phase, Trigger], Transition]

#: The phases each flavour never enters: ArduPilot takes off in GUIDED (unless it follows),
#: PX4 has no GUIDED switch, interlock or run-up.
UNUSED = {
    ("ardupilot", "setpoints"): {Phase.OFFBOARD_PREP, Phase.OFFBOARD},
    ("ardupilot", "follow"): set(),
    ("px4", "setpoints"): {Phase.SET_GUIDED, Phase.INTERLOCK, Phase.RUNUP},
    ("px4", "follow"): {Phase.SET_GUIDED, Phase.INTERLOCK, Phase.RUNUP},
}
VARIANTS = [
    (flavor, control, missing)
    for flavor, control in UNUSED
    for missing in ("hold", "return", "land")
]


def _table(flavor: str, control: str, missing: str) -> Table:
    cfg = MissionConfig(flavor=flavor, control=control, missing_action=missing)  # type: ignore[arg-type]
    return build_table(cfg)


def _resume_targets(table: Table, seen: set[Phase]) -> set[Phase]:
    """Where HOLD's ``back`` can lead: the (reached) phases a hold is entered from, resumed."""
    left = {p for (p, _), tr in table.items() if tr.to is Phase.HOLD and p in seen}
    out = {Phase.TRANSIT if p in REAPPROACH else p for p in left}
    if out & LEG_PHASES:
        out.add(Phase.CLIMB)  # a leg phase with no leg left resumes climbing
    return out


def _successors(table: Table, phase: Phase, seen: set[Phase]) -> set[Phase]:
    out: set[Phase] = set()
    for (p, _), tr in table.items():
        if p is not phase or tr.to == "stay":
            continue
        out |= _resume_targets(table, seen) if tr.to == "back" else {tr.to}  # type: ignore[arg-type]
    return out


@pytest.mark.parametrize(("flavor", "control", "missing"), VARIANTS)
def test_every_row_leads_to_a_phase(flavor: str, control: str, missing: str) -> None:
    table = _table(flavor, control, missing)
    for (phase, trigger), tr in table.items():
        assert isinstance(phase, Phase) and isinstance(trigger, Trigger)
        assert tr.to in ("stay", "back") or isinstance(tr.to, Phase), (phase, trigger, tr)
        if tr.to == "back":
            assert phase is Phase.HOLD
        assert all(callable(a) for a in tr.actions)
    assert set(TICK) <= set(Phase) and set(ENTRY) <= set(Phase)


@pytest.mark.parametrize(("flavor", "control", "missing"), VARIANTS)
def test_every_phase_the_flavor_uses_is_reachable_from_idle(
    flavor: str, control: str, missing: str
) -> None:
    table = _table(flavor, control, missing)
    seen = {Phase.IDLE}
    while True:  # to a fixed point: HOLD's resume leads back to any phase that paused
        more = set().union(*(_successors(table, p, seen) for p in seen)) - seen
        if not more:
            break
        seen |= more
    assert seen == set(Phase) - UNUSED[(flavor, control)]
    assert seen >= FINAL_PHASES


@pytest.mark.parametrize(("flavor", "control", "missing"), VARIANTS)
def test_final_phases_have_no_way_out(flavor: str, control: str, missing: str) -> None:
    table = _table(flavor, control, missing)
    for phase in FINAL_PHASES:
        assert _successors(table, phase, set(Phase)) == set()
        assert phase not in TICK  # no guard runs there either
        rows = {t: tr for (p, t), tr in table.items() if p is phase}
        # what the table says: late acknowledgements and target jumps are expected, nothing else
        assert set(rows) == {
            Trigger.INTERLOCK_RAISED,
            Trigger.TAKEOFF_ACCEPTED,
            Trigger.LAND_ACCEPTED,
            Trigger.TARGET_JUMP,
        }
        assert all(tr.to == "stay" and not tr.actions for tr in rows.values())


def test_missing_action_chooses_the_row() -> None:
    to = {m: _table("px4", "setpoints", m)[(Phase.DESCEND, Trigger.TARGETS_MISSING)].to for m in
          ("hold", "return", "land")}  # fmt: skip
    assert to == {"hold": Phase.HOLD, "return": Phase.RETURNING, "land": Phase.LANDING}


def test_an_unexpected_trigger_is_recorded_not_dropped() -> None:
    mission = Mission(MissionConfig())
    ctx = mission.ctx
    ctx.now = 3.0
    assert (Phase.IDLE, Trigger.ALIGNED) not in ctx.table
    assert fire(ctx, Trigger.ALIGNED, "0.10 m") is False
    assert mission.phase is Phase.IDLE
    assert ctx.out == [Record(3.0, "info", "unexpected aligned", "in idle: 0.10 m")]


def test_an_unexpected_event_is_noted_through_the_public_face() -> None:
    mission = Mission(MissionConfig())
    out = mission.handle(OperatorAction("pause"), 1.0)
    assert Record(1.0, "info", "pause ignored", "mission idle") in out
    assert mission.phase is Phase.IDLE
    out = mission.handle(OperatorAction("start"), 2.0)
    assert mission.phase is Phase.PREFLIGHT
    out = mission.handle(OperatorAction("resume"), 2.5)
    assert Record(2.5, "info", "resume ignored", "not holding (preflight)") in out


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_a_whole_mission_fires_only_triggers_the_table_has(
    world_factory: Factory, flavor: str
) -> None:
    w = world_factory(flavor=flavor, turn_deg_s=2.0)
    w.operator("start")
    w.run(lambda w: w.mission.phase is Phase.DONE, max_s=600)
    assert w.mission.report.delivered == [1, 2, 3, 4]
    assert [n for n in w.names("info") if n.startswith("unexpected")] == []
