"""ArduPilot's AP_Follow rules, as the simulated helicopter takes a lead and flies FOLLOW.

What a real ArduPilot does (libraries/AP_Follow, ArduCopter's mode_follow), and so the
simulator:

- FOLLOW is refused unless FOLL_ENABLE is 1 (its default is 0): "Set FOLL_ENABLE = 1".
- The lead is the system FOLL_SYSID; with 0, the first system heard sending
  GLOBAL_POSITION_INT or FOLLOW_TARGET becomes it (written into FOLL_SYSID), and is forgotten
  after 10 s without its messages. The vehicle's own system id is never the lead; a position
  of exactly 0, 0 is ignored.
- The lead's altitude by FOLL_ALT_TYPE: 1 (the default) GLOBAL_POSITION_INT's relative_alt,
  compared with the helicopter's own height above home; 0 its alt, above mean sea level.
- Offsets FOLL_OFS_X/Y/Z (NED, z down; along the lead's heading with FOLL_OFS_TYPE 1, from
  GLOBAL_POSITION_INT's hdg, UINT16_MAX for unknown). All three 0: on the first target in
  FOLLOW they are set to where the helicopter is from the lead, so it keeps that separation,
  and set back to 0 when it leaves FOLLOW.
- A lead farther than FOLL_DIST_MAX is no target (the helicopter holds).
"""

from __future__ import annotations

import math

from sim_vehicle.heli.params import Params

SYSID_FORGET_S = 10.0  # AP_FOLLOW_SYSID_TIMEOUT_MS
REFUSED = "Set FOLL_ENABLE = 1"


class LeadFilter:
    """Which sender is the lead (AP_Follow::handle_msg), FOLL_SYSID 0 included."""

    def __init__(self) -> None:
        self.automatic = False  # FOLL_SYSID was 0 and the first sender was written into it
        self.heard_s = -math.inf

    def accepts(self, params: Params, own_sysid: int, sender: int, now: float) -> bool:
        """Whether a position from ``sender`` at ``now`` is the lead's."""
        if not params["FOLL_ENABLE"] or sender == own_sysid:
            return False
        wanted = int(params["FOLL_SYSID"])
        if wanted and sender != wanted:
            if self.automatic and now - self.heard_s > SYSID_FORGET_S:
                params.set("FOLL_SYSID", 0.0)  # forget who we followed
                self.automatic = False
            return False
        if not wanted:
            params.set("FOLL_SYSID", float(sender))
            self.automatic = True
        self.heard_s = now
        return True


def offsets_ned(params: Params, heading_deg: float | None) -> tuple[float, float, float] | None:
    """FOLL_OFS_X/Y/Z in NED (rotated by the lead's heading for FOLL_OFS_TYPE 1); None when
    they are relative and the lead's heading is unknown (no target then)."""
    x, y, z = params["FOLL_OFS_X"], params["FOLL_OFS_Y"], params["FOLL_OFS_Z"]
    if (x, y, z) == (0.0, 0.0, 0.0) or params["FOLL_OFS_TYPE"] < 1:
        return x, y, z
    if heading_deg is None:
        return None
    return (*_rotated(x, y, heading_deg), z)


def init_offsets(params: Params, apart_ned: tuple[float, float, float],
                 heading_deg: float | None) -> bool:  # fmt: skip
    """With all offsets 0, set them to ``apart_ned`` (the helicopter from the lead, NED; in
    the lead's frame for FOLL_OFS_TYPE 1 with a heading, else NED and FOLL_OFS_TYPE 0).
    Returns whether it did."""
    if (params["FOLL_OFS_X"], params["FOLL_OFS_Y"], params["FOLL_OFS_Z"]) != (0.0, 0.0, 0.0):
        return False
    n, e, d = apart_ned
    if params["FOLL_OFS_TYPE"] >= 1 and heading_deg is not None:
        n, e = _rotated(n, e, -heading_deg)
    else:
        params.set("FOLL_OFS_TYPE", 0.0)
    for name, value in (("FOLL_OFS_X", n), ("FOLL_OFS_Y", e), ("FOLL_OFS_Z", d)):
        params.set(name, value)
    return True


def clear_offsets(params: Params) -> None:
    for name in ("FOLL_OFS_X", "FOLL_OFS_Y", "FOLL_OFS_Z"):
        params.set(name, 0.0)


def _rotated(x: float, y: float, angle_deg: float) -> tuple[float, float]:
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    return x * c - y * s, y * c + x * s
