"""How much faster than real time the simulated helicopter runs, alone and with the platform.

The peer is real time: each figure is simulated seconds per wall-clock second on one core.
The helicopter flies a take-off and then tracks grab point 1 of the moving platform (GUIDED
position plus velocity set-points at 20 Hz, as guidance sends them) with gusts on, with its
MAVLink tick (streams at 10 Hz) running; nothing is sent anywhere. Target: at least 50x for
helicopter and platform together (issue 4). ``benchmarks/sim.py`` (the platform's) may call
``heli_factor`` and ``both_factor``.

    python benchmarks/sim_heli.py [SECONDS]
"""

from __future__ import annotations

import sys
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sim_vehicle.heli.vehicle import SimVehicle

M = mavlink
DT = 1.0 / 250.0
PARAMS = {"SIM_GPS_DELAY": 1.0, "H_RSC_RUNUP_TIME": 2.0, "SIM_INTERLOCK_BOOT": 0.0,
          "SIM_ARM_SETTLE": 0.0, "SIM_WIND_SPD": 3.0,
          "SIM_WIND_TURB": 0.5, "SIM_SEED": 1.0}  # fmt: skip


def _prepare(v: SimVehicle, gcs: M.MAVLink) -> float:
    now = 0.0

    def cmd(c: int, *p: float) -> None:
        v.feed(gcs.command_long_encode(1, 1, c, 0, *p, *[0.0] * (7 - len(p))).pack(gcs), now)

    for _ in range(int(1.5 / DT)):
        now += DT
        v.step(now, DT)
    v.feed(gcs.request_data_stream_encode(1, 1, 0, 10, 1).pack(gcs), now)
    cmd(M.MAV_CMD_DO_SET_MODE, 1, 4)
    cmd(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    cmd(M.MAV_CMD_DO_AUX_FUNCTION, 32, 2)
    cmd(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 8)
    return now


def _fly(v: SimVehicle, gcs: M.MAVLink, seconds: float, deck: object | None) -> float:
    """Step for ``seconds`` of simulated time; returns the wall-clock time it took."""
    now = _prepare(v, gcs)
    steps = int(seconds / DT)
    start = time.perf_counter()
    for k in range(steps):
        now += DT
        if deck is not None:
            while deck.time_s < now:  # type: ignore[attr-defined]
                deck.step(now)  # type: ignore[attr-defined]
        v.step(now, DT)
        if k % 5 == 0:
            v.tick(now)
        if k % 12 == 0 and deck is not None:
            lat, lon = deck.point_positions()[0]  # type: ignore[attr-defined]
            vn, ve = deck.velocity_ne()  # type: ignore[attr-defined]
            sp = gcs.set_position_target_global_int_encode(
                0, 1, 1, 6, 0b110111000000, round(lat * 1e7), round(lon * 1e7), 8.0,
                vn, ve, 0, 0, 0, 0, 0, 0,
            )  # fmt: skip
            v.feed(sp.pack(gcs), now)
    return time.perf_counter() - start


def heli_factor(seconds: float = 120.0) -> float:
    v = SimVehicle("ardupilot", params=PARAMS)
    return seconds / _fly(v, M.MAVLink(None, 255, 190), seconds, None)


def both_factor(seconds: float = 120.0) -> float:
    from sim_vehicle.platform.world import PlatformSim

    deck = PlatformSim()
    lat, lon = deck.latlon(*deck.takeoff_ne_m)
    v = SimVehicle("ardupilot", (lat, lon, deck.deck_alt_m - 1.0), deck=deck, params=PARAMS)
    return seconds / _fly(v, M.MAVLink(None, 255, 190), seconds, deck)


def main() -> int:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 120.0
    h = heli_factor(seconds)
    b = both_factor(seconds)
    print(f"helicopter alone (250 Hz physics + autopilot + MAVLink): {h:.0f}x real time")
    print(f"helicopter + platform together: {b:.0f}x real time (target >= 50x)")
    return 0 if b >= 50 else 1


if __name__ == "__main__":
    sys.exit(main())
