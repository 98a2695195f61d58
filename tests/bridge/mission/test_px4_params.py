"""The preflight sets PX4's offboard-loss and data-link-loss failsafes and arms only once PX4
has read them back.

Against the simulated helicopter's px4 flavour (``sim_loop.SimRun``: the mission's commands as
MAVLink bytes through ``CommandEncoder``, PARAM_SET answered by the simulator's PARAM_VALUE in
PX4's bytewise integer encoding, read back through ``events_from_mavlink``), on plain ``now``
floats. Then the set-points stop (the bridge gone) and the simulator runs the action set.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from bridge.mission import MissionConfig, Phase
from bridge.mission.commands import WriteParam
from bridge.mission.config import config_problems
from bridge.mission.px4_params import wanted
from bridge.param_wire import INT32, REAL32, from_wire, to_wire

sys.path.insert(0, str(Path(__file__).parent))
from sim_loop import DT, SimRun


def test_px4_integers_travel_as_their_bytes_and_come_back() -> None:
    wire, kind = to_wire(5, True, "px4")
    assert kind == INT32 and wire != 5.0 and from_wire(wire, kind, "px4") == 5.0
    assert to_wire(5, True, "ardupilot") == (5.0, INT32)  # ArduPilot casts
    assert from_wire(5.0, INT32, "ardupilot") == 5.0
    assert to_wire(0.8, False, "px4") == (0.8, REAL32) and from_wire(0.8, REAL32, "px4") == 0.8


def test_the_parameters_asked_for_by_flavour_and_setting() -> None:
    px4 = MissionConfig(flavor="px4", px4_offboard_loss_s=0.7, px4_offboard_loss_action="land",
                        px4_datalink_loss_s=6, px4_datalink_loss_action="return")  # fmt: skip
    assert [(w.name, w.value, w.integer) for w in wanted(px4)] == [
        ("COM_OF_LOSS_T", 0.7, False), ("COM_OBL_RC_ACT", 4.0, True),
        ("COM_DL_LOSS_T", 6.0, True), ("NAV_DLL_ACT", 2.0, True),
    ]  # fmt: skip
    defaults = [(w.name, w.value) for w in wanted(MissionConfig(flavor="px4"))]
    assert defaults[2:] == [("COM_DL_LOSS_T", 10.0), ("NAV_DLL_ACT", 1.0)]  # 10 s, hold
    assert wanted(MissionConfig(flavor="ardupilot")) == ()
    assert wanted(MissionConfig(flavor="px4", px4_set_failsafes=False)) == ()
    with pytest.raises(ValueError, match="px4_offboard_loss_s must be at most 60"):
        MissionConfig(flavor="px4", px4_offboard_loss_s=61.0)
    assert config_problems(MissionConfig(px4_offboard_loss_s=60.0)) == []
    for bad in (4, 301):
        with pytest.raises(ValueError, match="px4_datalink_loss_s must be 5-300"):
            MissionConfig(flavor="px4", px4_datalink_loss_s=bad)
    with pytest.raises(ValueError, match="px4_datalink_loss_action must be hold, return or land"):
        MissionConfig(flavor="px4", px4_datalink_loss_action="terminate")  # type: ignore[arg-type]


def _armed_run(**mission_kw: object) -> SimRun:
    run = SimRun(flavor="px4", mission_kw=mission_kw)
    run.start()
    run.run_until(Phase.ARMING, max_s=60)
    assert run.mission.phase is Phase.ARMING, run.records[-5:]
    return run


@pytest.mark.parametrize(
    ("action", "code", "dl_code"), [("hold", 5.0, 1), ("land", 4.0, 3), ("return", 3.0, 2)]
)
def test_preflight_sets_px4s_failsafes_and_reads_them_back(
    action: str, code: float, dl_code: int
) -> None:
    run = _armed_run(px4_offboard_loss_s=0.7, px4_offboard_loss_action=action,
                     px4_datalink_loss_s=7, px4_datalink_loss_action=action)  # fmt: skip
    assert run.heli.params["COM_OF_LOSS_T"] == pytest.approx(0.7)
    assert run.heli.params["COM_OBL_RC_ACT"] == code
    assert (run.heli.params["COM_DL_LOSS_T"], run.heli.params["NAV_DLL_ACT"]) == (7.0, dl_code)
    notes = [r.detail for r in run.records if r.name == "PX4 failsafes"]
    assert notes == [f"COM_OF_LOSS_T 0.7 s, COM_OBL_RC_ACT {code:g} ({action}), "
                     f"COM_DL_LOSS_T 7 s, NAV_DLL_ACT {dl_code} ({action})"], notes  # fmt: skip
    # the preflight waited for the read-back before it passed
    waited = [r.detail for r in run.records if r.name == "preflight waiting"]
    assert any("PX4 COM_OBL_RC_ACT not reported (setting" in d for d in waited), waited


def test_preflight_leaves_px4s_parameters_alone_when_told() -> None:
    run = _armed_run(px4_set_failsafes=False)
    assert run.heli.params["COM_OBL_RC_ACT"] == 0.0  # PX4's own default, untouched
    assert run.heli.params["NAV_DLL_ACT"] == 0.0
    assert "PX4 failsafes" not in run.names()


def test_a_write_not_read_back_is_sent_again_and_holds_the_preflight() -> None:
    """A vehicle that never answers PARAM_SET: the mission does not arm, and asks again."""
    run = SimRun(flavor="px4", mission_kw={"px4_offboard_loss_action": "land"})
    sent: list[WriteParam] = []
    feed = run.heli.feed

    def deaf(data: bytes, now: float) -> bytes:
        msgs = run.parser.parse_buffer(data) or []
        if any(m.get_type() == "PARAM_SET" for m in msgs):
            sent.append(WriteParam(msgs[0].param_id, 0.0))
            return b""
        return feed(data, now)

    run.heli.feed = deaf  # type: ignore[method-assign]
    run.start()
    run.run_until(Phase.ARMING, max_s=30)
    assert run.mission.phase is Phase.PREFLIGHT
    assert len([w for w in sent if w.name == "COM_OBL_RC_ACT"]) >= 5  # every 2 s


@pytest.mark.parametrize(("action", "mode"), [("hold", "AUTO.LOITER"), ("land", "AUTO.LAND")])
def test_set_points_stopped_in_flight_end_in_the_action_set(action: str, mode: str) -> None:
    run = SimRun(flavor="px4", mission_kw={"px4_offboard_loss_action": action})
    run.start()
    run.run_until(Phase.TRANSIT, max_s=200)
    assert run.mission.phase is Phase.TRANSIT and run.heli.mode_name == "OFFBOARD"
    stopped = run.now
    while run.heli.mode_name == "OFFBOARD" and run.now < stopped + 5.0:  # the bridge is gone
        run.now += DT
        run.heli.step(run.now, DT)
        run.heli.tick(run.now)
    assert run.heli.mode_name == mode, run.heli.statustexts[-3:]
    assert run.now - stopped == pytest.approx(1.0, abs=0.1)  # COM_OF_LOSS_T, 1 s
