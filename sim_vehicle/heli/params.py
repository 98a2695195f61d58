"""The helicopter's parameter table: gains, limits and behaviour, ArduPilot-style names.

One ``Params`` object is shared by the dynamics' users, the autopilot and the MAVLink
parameter protocol, so a PARAM_SET takes effect at the next step. Names follow ArduPilot
(``ATC_RAT_PIT_P``, ``PSC_VELXY_P`` ...) for the gains in both flavours; the behaviour
parameters follow each autopilot (``H_RSC_RUNUP_TIME``, ``FOLL_*``, ``FS_GCS_*`` for
ardupilot; ``MIS_TAKEOFF_ALT``, ``COM_OF_LOSS_T``, ``COM_SPOOLUP_TIME``, ``NAV_DLL_ACT`` for
px4). ``SIM_*`` parameters configure the simulator itself.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Final

from bridge.rig import HOOK_LENGTH_M

#: Gains and limits of the cascaded loops (autopilot.py), shared by both flavours.
GAINS: Final[dict[str, float]] = {
    # angular-rate stability augmentation: per-unit cyclic (or pedal) per rad/s of error
    "ATC_RAT_RLL_P": 0.80,
    "ATC_RAT_RLL_I": 3.0,
    "ATC_RAT_RLL_D": 0.0,
    "ATC_RAT_PIT_P": 0.80,
    "ATC_RAT_PIT_I": 3.0,
    "ATC_RAT_PIT_D": 0.0,
    "ATC_RAT_YAW_P": 0.35,
    "ATC_RAT_YAW_I": 0.40,
    "ATC_RAT_YAW_D": 0.0,
    # attitude: rad/s per rad of error
    "ATC_ANG_RLL_P": 4.5,
    "ATC_ANG_PIT_P": 4.5,
    "ATC_ANG_YAW_P": 2.5,
    "ATC_RATE_Y_MAX": 90.0,  # deg/s
    "ANGLE_MAX": 2500.0,  # centidegrees, as ArduCopter
    # horizontal velocity: m/s^2 per m/s, with velocity feed-forward
    "PSC_VELXY_P": 1.6,
    "PSC_VELXY_I": 0.3,
    "PSC_VELXY_D": 0.0,
    "PSC_VELXY_FF": 1.0,
    # horizontal position: m/s per m
    "PSC_POSXY_P": 0.8,
    # height: position -> climb rate -> collective
    "PSC_POSZ_P": 1.0,
    "PSC_VELZ_P": 0.25,
    "PSC_VELZ_I": 0.35,
    "PSC_VELZ_D": 0.0,
    "PILOT_SPEED_UP": 250.0,  # cm/s, maximum climb rate
    "PILOT_SPEED_DN": 150.0,  # cm/s, maximum descent rate
    "LAND_SPEED": 50.0,  # cm/s, final descent
    "WPNAV_SPEED": 500.0,  # cm/s, horizontal speed limit of position control
    "WPNAV_ACCEL": 250.0,  # cm/s^2
    "H_COL_HOVER": 0.5,  # collective that hovers the empty helicopter
    "H_COL2YAW": 0.3,  # pedal per unit collective: feed-forward of the main rotor's torque
}

#: The airframe (dynamics.py) and the simulator.
SIM: Final[dict[str, float]] = {
    "SIM_MASS_KG": 12.0,
    "SIM_BUCKET_KG": 1.5,
    "SIM_HOOK_M": HOOK_LENGTH_M,  # hook line below the reference point (the bridge's default)
    "SIM_WIND_SPD": 0.0,  # m/s mean wind
    "SIM_WIND_DIR": 0.0,  # deg, direction the wind comes from
    "SIM_WIND_TURB": 0.0,  # m/s standard deviation of the gusts
    "SIM_GPS_DELAY": 20.0,  # s from boot until GPS and estimator are ready
    "SIM_SEED": 0.0,
    "SYSID_THISMAV": 1.0,
    "SYSID_MYGCS": 255.0,
}

ARDUPILOT: Final[dict[str, float]] = {
    "FRAME_CLASS": 6.0,  # heli
    "H_RSC_MODE": 1.0,
    "H_RSC_RUNUP_TIME": 10.0,  # s, rotor run-up after the interlock is engaged
    "H_RSC_SETPOINT": 70.0,
    "ARMING_CHECK": 1.0,
    "DISARM_DELAY": 10.0,  # s: armed with the interlock low this long -> disarm
    # As ArduPilot's heli SITL: the interlock engaged at boot (its RC8 is held at 1500), and
    # arming refused ("Accels inconsistent") until the pre-arm checks have run this long; they
    # first run once the interlock is low (AP_Arming::ins_accels_consistent's 10 s).
    "SIM_INTERLOCK_BOOT": 1.0,
    "SIM_ARM_SETTLE": 10.0,  # s
    "RTL_ALT": 1500.0,  # cm
    "RTL_ALT_FINAL": 0.0,
    "FS_GCS_ENABLE": 1.0,  # 0 off, 1 RTL, 5 land
    "FS_GCS_TIMEOUT": 5.0,  # s
    "FENCE_ENABLE": 1.0,
    "FENCE_ACTION": 1.0,  # 1 RTL, 2 land
    "FENCE_RADIUS": 300.0,  # m
    "FENCE_ALT_MAX": 100.0,  # m
    "FOLL_ENABLE": 0.0,  # ArduPilot's default: FOLLOW is refused until it is 1
    "FOLL_SYSID": 0.0,  # 0: the first sender of GLOBAL_POSITION_INT or FOLLOW_TARGET
    "FOLL_OFS_X": 0.0,
    "FOLL_OFS_Y": 0.0,
    "FOLL_OFS_Z": 0.0,
    "FOLL_OFS_TYPE": 0.0,  # 0 NED, 1 relative to the target's heading
    "FOLL_ALT_TYPE": 1.0,  # 1 relative_alt (above home), 0 alt (above mean sea level)
    "FOLL_YAW_BEHAVE": 1.0,
    "FOLL_POS_P": 0.1,
    "FOLL_DIST_MAX": 100.0,
    "FOLL_TIMEOUT": 3.0,  # s: the lead is lost when its messages are older
    "GUID_TIMEOUT": 3.0,  # s: velocity/acceleration targets time out
    "GRIP_ENABLE": 1.0,
}

PX4: Final[dict[str, float]] = {
    "MAV_TYPE": 4.0,
    "MIS_TAKEOFF_ALT": 2.5,  # m
    "COM_SPOOLUP_TIME": 10.0,  # s after arming before a take-off climbs
    "COM_OF_LOSS_T": 1.0,  # s without offboard set-points -> failsafe (PX4 main: 1.0)
    # 0 position, 1 altitude, 2 manual (without RC: return), 3 return, 4 land, 5 hold
    "COM_OBL_RC_ACT": 0.0,
    "COM_DL_LOSS_T": 10.0,  # s without GCS heartbeat (an INT32 on PX4)
    "NAV_DLL_ACT": 0.0,  # 0 disabled, 1 hold, 2 RTL, 3 land
    "COM_DISARM_LAND": 2.0,  # s on the ground before auto-disarm
    "COM_DISARM_PRFLT": 10.0,  # s armed without take-off before auto-disarm
    "RTL_RETURN_ALT": 15.0,  # m
    "GF_ACTION": 2.0,  # 1 warn, 2 hold, 3 RTL, 4 terminate(=land here), 5 land
    "GF_MAX_HOR_DIST": 0.0,  # m, 0 off (PX4's default)
    "GF_MAX_VER_DIST": 0.0,  # m, 0 off (PX4's default)
    "FLW_TGT_DST": 8.0,  # m, horizontal distance from the followed target
    "FLW_TGT_HT": 8.0,  # m, height above home while following
    "FLW_TGT_FA": 180.0,  # deg from the target's course: 180 behind, 0 in front, 90 right
    "FLW_TGT_RS": 0.1,  # PX4's target filter responsiveness (0.1-1), not simulated
    "MPC_XY_VEL_MAX": 5.0,
    "MPC_ACC_HOR": 3.0,  # m/s/s, the braking Hold plans for (its stop point, flight.py)
    "MPC_Z_VEL_MAX_UP": 2.5,
    "MPC_LAND_SPEED": 0.5,
}

#: Parameters that are integers on the wire (MAV_PARAM_TYPE_INT32); the rest are REAL32.
INTEGER: Final[frozenset[str]] = frozenset(
    {
        "FRAME_CLASS",
        "H_RSC_MODE",
        "H_RSC_SETPOINT",
        "ARMING_CHECK",
        "FS_GCS_ENABLE",
        "FENCE_ENABLE",
        "FENCE_ACTION",
        "FOLL_ENABLE",
        "FOLL_SYSID",
        "FOLL_OFS_TYPE",
        "FOLL_ALT_TYPE",
        "FOLL_YAW_BEHAVE",
        "GRIP_ENABLE",
        "MAV_TYPE",
        "COM_OBL_RC_ACT",
        "NAV_DLL_ACT",
        "COM_DL_LOSS_T",
        "GF_ACTION",
        "SYSID_THISMAV",
        "SYSID_MYGCS",
        "SIM_SEED",
    }
)


class ParamError(ValueError):
    """An unknown parameter name, or a value that is not a finite number."""


class Params:
    """An ordered table of named float parameters (integers are kept as whole floats)."""

    def __init__(self, flavor: str, overrides: dict[str, float] | None = None) -> None:
        if flavor not in ("ardupilot", "px4"):
            raise ParamError(f"unknown flavour {flavor!r} (ardupilot or px4)")
        table = dict(GAINS)
        table.update(SIM)
        table.update(ARDUPILOT if flavor == "ardupilot" else PX4)
        self._values = table
        for name, value in (overrides or {}).items():
            self.set(name, value)

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __contains__(self, name: object) -> bool:
        return name in self._values

    def __len__(self) -> int:
        return len(self._values)

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def names(self) -> list[str]:
        """Names in table order (the order of PARAM_VALUE's param_index)."""
        return list(self._values)

    def index(self, name: str) -> int:
        return self.names().index(name)

    def set(self, name: str, value: float) -> float:
        """Set a parameter; integers are rounded. Returns the value stored."""
        if name not in self._values:
            raise ParamError(f"unknown parameter {name}")
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ParamError(f"{name}: value must be a finite number")
        if name in INTEGER:
            value = float(round(value))
        self._values[name] = value
        return value

    def is_integer(self, name: str) -> bool:
        return name in INTEGER


def parse_assignment(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` (a command-line override) to a pair; ParamError names what is wrong."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise ParamError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name.strip().upper(), float(value)
    except ValueError:
        raise ParamError(f"{name}: {value!r} is not a number") from None
