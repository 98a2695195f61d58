"""``deckhand sim heli``'s options: light to import (``deckhand --help`` builds them)."""

from __future__ import annotations

from typing import Any

#: The original test field, metres above mean sea level.
DEFAULT_HOME = (32.0356, 118.8146, 10.0)

HELP = "simulate the helicopter: dynamics, autopilot and a MAVLink vehicle on links"


def add_arguments(p: Any) -> None:
    p.add_argument("--mavlink", action="append", default=[], metavar="URL",
                   help="MAVLink link (repeatable): udpout:127.0.0.1:14540 sends there, "
                        "udp:HOST:PORT listens, tcp:/tcpin:/serial: as everywhere")  # fmt: skip
    p.add_argument("--flavor", choices=("ardupilot", "px4"), default="ardupilot",
                   help="whose rules to follow (default ardupilot)")  # fmt: skip
    home = ",".join(str(x) for x in DEFAULT_HOME)
    p.add_argument("--home", default=home, metavar="LAT,LON,ALT",
                   help=f"take-off point, degrees and metres AMSL (default {home})")  # fmt: skip
    p.add_argument("--speedup", default="1", metavar="N|max",
                   help="run N times faster than real time, or max (default 1)")  # fmt: skip
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="sign MAVLink 2 and refuse unsigned messages (32 bytes, hex or passphrase)",
    )
    p.add_argument("--deck-from", metavar="URL",
                   help="listen for the platform's TARGETS (and STATUS) on this link and judge "
                   "DO_GRIPPER against them, e.g. udp:127.0.0.1:14601 fed by deckhand sim "
                   "platform --out udpout:127.0.0.1:14601 (without it, every DO_GRIPPER is "
                   "refused: no deck)")  # fmt: skip
    p.add_argument("--seed", type=int, default=None, help="random seed of the gusts")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter at start (repeatable), e.g. SIM_GPS_DELAY=2")  # fmt: skip
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S seconds of simulated time")  # fmt: skip
