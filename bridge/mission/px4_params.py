"""PX4's own failsafes, set by the preflight: written, then read back before the mission arms.

PX4 leaves OFFBOARD when our set-points stop for COM_OF_LOSS_T and then runs COM_OBL_RC_ACT
(PX4's parameter reference, commander_params.yaml on main: 0 position, 1 altitude,
2 stabilized, 3 return, 4 land, 5 hold, 6 terminate, 7 disarm; 0 is PX4's default, and without
a manual controller the position mode cannot run, so PX4 returns). The preflight sets both
from ``px4_offboard_loss_s`` and ``px4_offboard_loss_action`` (PARAM_SET, again every
``command_retry_s`` until the vehicle's PARAM_VALUE says so): the mission does not arm until
PX4 has reported each value, and notes them once. ``px4_set_failsafes = false`` leaves PX4's
parameters alone.

The bridge is PX4's ground station on its link (its HEARTBEAT is MAV_TYPE_GCS): PX4 calls the
data link lost after COM_DL_LOSS_T without one and then runs NAV_DLL_ACT (0 disabled, PX4's
default; 1 hold, 2 return, 3 land, 5 terminate, 6 disarm; not while landing, nor in the modes
COM_DLL_EXCEPT exempts, none by default). The preflight sets both from ``px4_datalink_loss_s``
and ``px4_datalink_loss_action``. COM_DL_LOSS_T is an INT32 on PX4, so whole seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from bridge.mission.commands import WriteParam
from bridge.mission.config import FailsafeAction, MissionConfig
from bridge.mission.context import MissionContext

#: COM_OBL_RC_ACT's values for the mission's safe actions.
OFFBOARD_LOSS_ACTIONS: Final[dict[FailsafeAction, int]] = {"hold": 5, "return": 3, "land": 4}
#: NAV_DLL_ACT's values for them (PX4's gcs_connection_loss_failsafe_mode).
DATALINK_LOSS_ACTIONS: Final[dict[FailsafeAction, int]] = {"hold": 1, "return": 2, "land": 3}


@dataclass(frozen=True, slots=True)
class Wanted:
    """One parameter the preflight sets: its value, and whether PX4 holds it as an INT32."""

    name: str
    value: float
    integer: bool
    shown: str  # how the note says it


def wanted(cfg: MissionConfig) -> tuple[Wanted, ...]:
    """The parameters the preflight writes on PX4 (none for ArduPilot, or when told not to)."""
    if cfg.flavor != "px4" or not cfg.px4_set_failsafes:
        return ()
    action, dl_action = cfg.px4_offboard_loss_action, cfg.px4_datalink_loss_action
    code, dl_code = OFFBOARD_LOSS_ACTIONS[action], DATALINK_LOSS_ACTIONS[dl_action]
    dl_s = cfg.px4_datalink_loss_s
    return (
        Wanted("COM_OF_LOSS_T", cfg.px4_offboard_loss_s, False, f"{cfg.px4_offboard_loss_s:g} s"),
        Wanted("COM_OBL_RC_ACT", float(code), True, f"{code} ({action})"),
        Wanted("COM_DL_LOSS_T", float(dl_s), True, f"{dl_s} s"),
        Wanted("NAV_DLL_ACT", float(dl_code), True, f"{dl_code} ({dl_action})"),
    )


def _holds(reported: float | None, want: Wanted) -> bool:
    """The vehicle's value is the one wanted (a REAL32 within its float's rounding)."""
    return reported is not None and abs(reported - want.value) <= 1e-4 * max(1.0, abs(want.value))


def problems(ctx: MissionContext) -> list[str]:
    """The parameters PX4 has not yet reported at their wanted values, as preflight problems."""
    out = []
    for w in wanted(ctx.cfg):
        got = ctx.world.params.get(w.name)
        if not _holds(got, w):
            says = "not reported" if got is None else f"reported {got:g}"
            out.append(f"PX4 {w.name} {says} (setting {w.value:g})")
    return out


def write(ctx: MissionContext) -> None:
    """PARAM_SET for each parameter not yet confirmed, again every ``command_retry_s``; one
    note once all are."""
    todo = [w for w in wanted(ctx.cfg) if not _holds(ctx.world.params.get(w.name), w)]
    if not todo:
        if wanted(ctx.cfg) and not ctx.params_confirmed:
            ctx.params_confirmed = True
            ctx.note("PX4 failsafes", ", ".join(f"{w.name} {w.shown}" for w in wanted(ctx.cfg)))
        return
    if ctx.params_at is None or ctx.now - ctx.params_at >= ctx.cfg.command_retry_s:
        ctx.params_at = ctx.now
        ctx.out.extend(WriteParam(w.name, w.value, w.integer) for w in todo)
