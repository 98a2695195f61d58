"""The mission's settings, with the defaults the issue names."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from bridge.guidance.hook_error import HookErrorConfig
from bridge.guidance.targeting import GuidanceConfig
from bridge.rig import ANTENNA_ABOVE_DECK_M
from bridge.station.vehicle_state import HEARTBEAT_TIMEOUT_S

FailsafeAction = Literal["hold", "return", "land"]
#: How the helicopter is flown: our set-points (GUIDED/OFFBOARD) or the autopilot's follow mode
Control = Literal["setpoints", "follow"]


@dataclass(frozen=True, slots=True)
class MissionConfig:
    """Everything the cargo mission can be told. Heights of the hook are above the deck."""

    flavor: Literal["ardupilot", "px4"] = "ardupilot"
    control: Control = "setpoints"
    guidance: GuidanceConfig = field(default_factory=GuidanceConfig)
    buckets: tuple[int, ...] = (1, 2, 3, 4)  # which buckets to carry, in order (i to i+4)
    # --- preflight
    #: The least platform GPS fix (STATUS fix_type) a mission flies with: 5, RTK float. Below
    #: it preflight waits and no descent is made; from it up to RTK fixed (6) a descent needs
    #: the predicted error within ``float_max_error_m``.
    platform_min_fix: int = 5
    #: Below RTK fixed, the most predicted hook error (the platform's GPS error included,
    #: ``bridge.mission.checks.predicted_error_m``) a descent may start with: half the 0.25 m
    #: a grab or a placing has, so that twice the predicted error still fits. RTK float's
    #: expected 0.25 m is over it: the demo on RTK float descended and dropped two buckets of
    #: four (hook 24 cm rms off the true point), so by default RTK float waits for RTK fixed.
    float_max_error_m: float = 0.12
    vehicle_min_fix: int = 3  # the helicopter GPS fix type the preflight needs (3: 3D)
    require_ekf: bool | None = None  # None: ArduPilot yes, PX4 no
    deck_alt_m: float | None = None  # None: STATUS antenna altitude - antenna_above_deck_m
    antenna_above_deck_m: float = ANTENNA_ABOVE_DECK_M  # bridge.rig: one default, measured
    # --- heights and speeds
    transit_height_m: float = 4.0  # the hook above the deck between points
    grab_height_m: float = 0.3  # the hook above the deck when it grabs
    release_height_m: float = 0.3  # the hook above the deck when it releases
    descend_speed_m_s: float = 0.5
    climb_speed_m_s: float = 1.0  # climb speed back to transit height
    alt_tolerance_m: float = 0.15  # a height counts as reached within this
    # --- alignment
    transit_capture_m: float = 1.5  # transit ends (align begins) this close to the point
    align_tolerance_m: float = 0.15  # aligned: the hook this close to the point, horizontally
    align_speed_tolerance_m_s: float = 0.2  # aligned: at most this fast relative to the point
    align_dwell_s: float = 1.0
    descent_abort_m: float = 0.4  # a descent this far off the point climbs back to align
    #: No descent (and a descent climbs back) while the hook's predicted error is over budget:
    #: the prediction's residuals, the turn and a swerve (``bridge.guidance.hook_error``).
    descent_gate: HookErrorConfig = field(default_factory=HookErrorConfig)
    # --- at the deck
    #: The gripper acts only after the hook has been within the place tolerance (and the
    #: align speed tolerance, at height) for the dwell. The simulator's and the original
    #: design's rule is 0.25 m of the true point; the mission sees its own estimate (the
    #: prediction and the helicopter's position), so it asks for less.
    place_tolerance_m: float = 0.15
    place_dwell_s: float = 0.5  # the dwell within the place tolerance before the gripper acts
    #: Not settled within this long at the deck (or drifted past ``descent_abort_m``): climb
    #: back to ALIGN and try again (a realign, counted in the report), the gripper unopened.
    place_timeout_s: float = 3.0
    #: The trim (``bridge.mission.heights.trimmed``): how fast guidance moves the set-point
    #: against the error the helicopter keeps in the platform's frame (0: no trim), and how far.
    trim_rate_1_s: float = 0.3
    trim_max_m: float = 0.5  # the trim at most
    trim_min_turn_deg_s: float = 2.0  # the trim works only while the platform turns this fast
    # --- gripper
    grab_retries: int = 2  # grabs tried again after a failed one, before the bucket is skipped
    gripper_timeout_s: float = 4.0  # no gripper report this long after the command: a failure
    gripper_ack_confirms: bool = False  # True: an accepted DO_GRIPPER ack is the outcome
    #: A gripper report answers the newest command of its action sent at most this long
    #: before; later than the phase's wait (a late grab) it still counts: the bucket is on.
    gripper_report_window_s: float = 10.0
    # --- failsafes
    target_stale_s: float = 0.5  # targets older: stale, no descent, climb to safety
    target_missing_s: float = 5.0  # targets older: missing, the missing_action
    missing_action: FailsafeAction = "hold"  # after target_missing_s: hold, return or land
    #: The vehicle is lost after this long without its HEARTBEAT (the station's default too).
    heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S
    #: No phase change for this long (outside IDLE and HOLD) and no other alarm active: one
    #: ``mission stalled in PHASE: REASON`` alarm (``bridge.mission.waiting``).
    stall_s: float = 60.0
    # --- geofence around the take-off point
    fence_radius_m: float = 100.0  # the geofence's radius around the take-off point
    fence_height_m: float = 30.0  # and this high above it; no set-point outside is sent
    # --- autopilot sequencing
    setpoint_period_s: float = 0.1  # the least rate of set-points while airborne (>2 Hz)
    #: The most: accepted TARGETS send a set-point each, but no closer together than this, so
    #: frames arriving far faster than the platform's 20 Hz do not flood the vehicle link.
    setpoint_min_interval_s: float = 0.025
    offboard_prestream_s: float = 1.5  # PX4: set-points streamed this long before OFFBOARD
    command_retry_s: float = 2.0  # an unanswered command is sent again after this
    command_attempts: int = 5  # sent this many times at most
    #: The rotor run-up when H_RSC_RUNUP_TIME cannot be read from the vehicle (its default is
    #: 10 s); a value read is waited for with ``runup_margin_s`` on top.
    runup_s: float = 12.0
    runup_margin_s: float = 2.0  # waited on top of the H_RSC_RUNUP_TIME read
    #: ARMING waits this long at most for the autopilot's pre-arm checks after a refusal.
    arming_timeout_s: float = 120.0
    # --- PX4's own failsafes, written in PREFLIGHT and read back before arming (PX4 flavour)
    #: PX4: the preflight sets COM_OF_LOSS_T and COM_OBL_RC_ACT and arms only once PX4 reads
    #: them back so (false: PX4's own values are left as they are, unchecked).
    px4_set_failsafes: bool = True
    #: PX4's COM_OF_LOSS_T: OFFBOARD this long without our set-points is lost (PX4's range
    #: 0-60 s, its default 1 s; deckhand streams at 10-20 Hz).
    px4_offboard_loss_s: float = 1.0
    #: PX4's COM_OBL_RC_ACT: what PX4 does when OFFBOARD is lost: hold (5, Hold mode), return
    #: (3) or land (4); PX4's default 0 (Position mode) needs a manual controller.
    px4_offboard_loss_action: FailsafeAction = "hold"
    #: PX4's COM_DL_LOSS_T: this long without the bridge's HEARTBEAT (the bridge is PX4's
    #: ground station on its link) is a lost data link (whole seconds, PX4's range 5-300 s, its
    #: default 10 s). Longer than ``px4_offboard_loss_s``: when the bridge stops, its
    #: set-points stop too and the offboard failsafe comes first.
    px4_datalink_loss_s: int = 10
    #: PX4's NAV_DLL_ACT: what PX4 does when the data link is lost: hold (1, Hold mode),
    #: return (2) or land (3); PX4's default 0 does nothing, in any mode.
    px4_datalink_loss_action: FailsafeAction = "hold"
    home_capture_m: float = 1.0  # the return ends this close to the take-off point

    def __post_init__(self) -> None:
        problems = config_problems(self)
        if problems:
            raise ValueError(f"mission config: {problems[0]}")

    @property
    def ekf_required(self) -> bool:
        return self.flavor == "ardupilot" if self.require_ekf is None else self.require_ekf

    @property
    def grab_attempts(self) -> int:
        return 1 + max(self.grab_retries, 0)


_POSITIVE = (
    "descend_speed_m_s", "climb_speed_m_s", "alt_tolerance_m", "transit_capture_m",
    "align_tolerance_m", "align_speed_tolerance_m_s", "descent_abort_m", "gripper_timeout_s",
    "gripper_report_window_s",
    "place_tolerance_m", "place_timeout_s",
    "target_stale_s", "target_missing_s", "heartbeat_timeout_s", "fence_radius_m",
    "fence_height_m", "setpoint_period_s", "setpoint_min_interval_s", "command_retry_s",
    "home_capture_m", "arming_timeout_s", "float_max_error_m", "stall_s",
    "px4_offboard_loss_s",
)  # fmt: skip


def config_problems(cfg: MissionConfig) -> list[str]:
    """What is wrong with a configuration (empty when nothing is)."""
    problems: list[str] = []
    if cfg.flavor not in ("ardupilot", "px4"):
        problems.append(f"flavor must be ardupilot or px4, got {cfg.flavor!r}")
    if cfg.control not in ("setpoints", "follow"):
        problems.append(f"control must be setpoints or follow, got {cfg.control!r}")
    if cfg.missing_action not in ("hold", "return", "land"):
        problems.append(f"missing_action must be hold, return or land, got {cfg.missing_action!r}")
    if cfg.px4_offboard_loss_s > 60.0:
        problems.append("px4_offboard_loss_s must be at most 60 (COM_OF_LOSS_T's range)")
    if cfg.px4_offboard_loss_action not in ("hold", "return", "land"):
        problems.append("px4_offboard_loss_action must be hold, return or land, "
                        f"got {cfg.px4_offboard_loss_action!r}")  # fmt: skip
    if not 5 <= cfg.px4_datalink_loss_s <= 300:
        problems.append("px4_datalink_loss_s must be 5-300 (COM_DL_LOSS_T's range)")
    if cfg.px4_datalink_loss_action not in ("hold", "return", "land"):
        problems.append("px4_datalink_loss_action must be hold, return or land, "
                        f"got {cfg.px4_datalink_loss_action!r}")  # fmt: skip
    if not cfg.buckets or any(b not in (1, 2, 3, 4) for b in cfg.buckets):
        problems.append(f"buckets must be some of 1..4, got {cfg.buckets}")
    problems += [f"{name} must be positive" for name in _POSITIVE if not getattr(cfg, name) > 0]
    if cfg.grab_retries < 0 or cfg.command_attempts < 1:
        problems.append("grab_retries must be >= 0 and command_attempts >= 1")
    for name in ("place_dwell_s", "trim_rate_1_s", "trim_max_m", "trim_min_turn_deg_s"):
        if not getattr(cfg, name) >= 0:
            problems.append(f"{name} must be >= 0")
    if cfg.target_missing_s < cfg.target_stale_s:
        problems.append("target_missing_s must not be shorter than target_stale_s")
    if cfg.setpoint_period_s >= 0.5:
        problems.append("setpoint_period_s must be under 0.5 s (PX4 needs more than 2 Hz)")
    return problems
