"""PX4's own failsafes as the bridge sets them, on real PX4 (SITL with SIH), on the production path.

``deckhand bridge --flavor px4`` and ``deckhand sim platform`` as subprocesses (``BridgeRun``),
PX4 on its offboard link. What PX4 holds is read from PX4 itself (``px4-param show`` in its own
shell).

- The preflight sets COM_OF_LOSS_T and COM_OBL_RC_ACT (``px4_offboard_loss_s``,
  ``px4_offboard_loss_action``) through either backend, and PX4 holds them before arming.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from bridge_run import BridgeRun
from px4_sitl import Px4Sitl

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(240)]

PYMAVLINK = ("--backend", "pymavlink", "--mode", "offboard")
BACKENDS = {"pymavlink": PYMAVLINK, "mavsdk": ("--backend", "mavsdk", "--mode", "offboard")}
LOSS_LAND = ("--set", "px4_offboard_loss_s=0.8", "--set", "px4_offboard_loss_action=land")


def await_state(run: BridgeRun, state: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while state not in run.states():
        assert run.alive(), run.err()[-3000:]
        assert time.monotonic() < deadline, (state, run.states(), run.err()[-3000:])
        time.sleep(0.5)


def px4_param(px4: Px4Sitl, name: str) -> float:
    """The value PX4 holds, from its own shell (``param show NAME``: ``x + NAME [i,j] : V``)."""
    out = px4.run("param", "show", "-a", name)  # -a: also before its module runs
    found = re.search(rf"{name}\s*\[[^]]*\]\s*:\s*(-?[0-9.]+)", out)
    assert found is not None, out
    return float(found.group(1))


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_preflight_sets_px4s_offboard_loss_failsafe_before_arming(
    px4: Px4Sitl, tmp_path: Path, backend: str
) -> None:
    """Not PX4's defaults (1 s, 0): 0.8 s and land (4), held by PX4 when the mission arms."""
    assert (px4_param(px4, "COM_OF_LOSS_T"), px4_param(px4, "COM_OBL_RC_ACT")) == (1.0, 0.0)
    run = BridgeRun(tmp_path, px4.vehicle_url, *BACKENDS[backend], *LOSS_LAND)
    try:
        await_state(run, "arming", 120)
        held = px4_param(px4, "COM_OF_LOSS_T"), px4_param(px4, "COM_OBL_RC_ACT")
    finally:
        run.stop()
    assert held == (pytest.approx(0.8), 4.0), held
    said = run.events("mission.info")
    assert "PX4 failsafes: COM_OF_LOSS_T 0.8 s, COM_OBL_RC_ACT 4 (land)" in said, said
    states = run.states()
    assert states.index("arming") == states.index("preflight") + 1, states
