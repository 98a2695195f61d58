"""A flight on the production path: ``deckhand bridge`` and ``deckhand sim platform`` as
subprocesses, on a vehicle that runs apart (ArduPilot's SITL, or ``deckhand sim heli``).

``Flight(workdir, case, speedup, vehicle_url, bridge_args, mode)`` saves the platform's true
survey offsets with ``deckhand survey --import`` (as a user would), then ``start`` runs the
bridge (``--start``, ``--mode MODE``, guided unless told, the rig's defaults, which are the
simulators', and ``bridge_args``, e.g. ``--flavor px4 --backend mavsdk``) and the platform,
both at ``speedup``. The bridge records into ``workdir/bridge.sqlite`` and logs into
``workdir/bridge.err``.
``start_sim_heli`` runs the project's own helicopter as its own process, with a second link
for a ``Watch`` and the platform's TARGETS for its cargo rules (``--deck-from``).
"""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO

from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.sitl.truth import Case
from sim_vehicle.sitl.watch import ONLY_TRUTH, Watch

CLI = (sys.executable, "-m", "gcs.cli")
#: The demo's set-up for the line course (gcs/demo/system.py: a 1 m/s descent, a 0.5 s dwell),
#: so the SITL flies as the demo does. Measured before the descent gate on the hook's predicted
#: error (s3-gate) was on main: with the bridge's defaults (0.5 m/s, 1 s) a descent took 7.4 s
#: of the 7.2 s the fixed 5 deg/s turn gate left after realigning from a U-turn, and the
#: mission cut every descent of one leg at the same phase of the course, 36.4 s apart, for good.
DEMO_SETUP = ("--descend-speed", "1.0", "--align-dwell", "0.5")
#: PX4's SIH has no gripper, yet PX4 answers DO_GRIPPER with IN_PROGRESS, then ACCEPTED
#: (measured on ../shared/px4-sitl): the accepted ACK is the outcome, as with PX4's payload
#: deliverer, which acknowledges once the gripper reports the action done.
PX4_RIG = ("--set", "gripper_ack_confirms=true")


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Flight:
    """The bridge and the platform simulator for one vehicle; ``stop`` ends both."""

    def __init__(
        self,
        workdir: Path,
        case: Case,
        speedup: float,
        vehicle_url: str,
        bridge_args: Sequence[str] = DEMO_SETUP,
        mode: str = "guided",
    ) -> None:
        self.workdir, self.case, self.speedup, self.mode = workdir, case, speedup, mode
        self.vehicle_url, self.bridge_args = vehicle_url, tuple(bridge_args)
        self.db = workdir / "bridge.sqlite"
        self.platform_port = free_udp_port()
        self.deck_port = free_udp_port()  # the platform's TARGETS for a sim heli's cargo
        self.bridge: subprocess.Popen[bytes] | None = None
        self.platform: subprocess.Popen[bytes] | None = None
        self._logs: list[IO[bytes]] = []

    @property
    def db_url(self) -> str:
        return f"sqlite:///{self.db}"

    def start(self) -> None:
        """Save the survey, then start the bridge and the platform."""
        self.workdir.mkdir(parents=True, exist_ok=True)
        self._save_survey()
        speed = ["--speedup", f"{self.speedup:g}"]
        platform = f"udp:127.0.0.1:{self.platform_port}"
        bridge = ["bridge", "--platform", platform, "--vehicle", self.vehicle_url]
        bridge += ["--mode", self.mode, "--db", self.db_url, "--start", *speed]
        self.bridge = self._run("bridge", [*bridge, *self.bridge_args])
        c = self.case
        links = ["--gs", f"udpout:127.0.0.1:{self.platform_port}"]
        links += ["--out", f"udpout:127.0.0.1:{self.deck_port}"]
        case = ["--course", c.course, "--speed", f"{c.speed_m_s:g}", "--gps", c.gps]
        case += ["--seed", str(c.seed)]
        self.platform = self._run("platform", ["sim", "platform", *links, *case, *speed])

    def _save_survey(self) -> None:
        """The platform's true offsets, saved as ``deckhand survey --import`` saves a file."""
        survey = self.workdir / "survey.csv"
        rows = PlatformSim().geometry.survey_offsets()
        lines = "".join(f"{i},{f!r},{r!r}\n" for i, (f, r) in enumerate(rows, start=1))
        survey.write_text("point,forward_m,right_m\n" + lines)
        cmd = [*CLI, "survey", "--import", str(survey), "--db", self.db_url]
        subprocess.run(cmd, check=True, capture_output=True)

    def _run(self, name: str, args: list[str]) -> subprocess.Popen[bytes]:
        log = open(self.workdir / f"{name}.err", "wb")  # noqa: SIM115
        self._logs.append(log)
        return subprocess.Popen([*CLI, *args], stdout=subprocess.DEVNULL, stderr=log)

    def check_alive(self) -> None:
        """Raises, with the bridge's last lines, if the bridge has exited."""
        if self.bridge is not None and self.bridge.poll() is not None:
            raise RuntimeError(
                f"the bridge exited ({self.bridge.returncode}): {self.log()[-3000:]}"
            )

    def log(self, name: str = "bridge") -> str:
        return (self.workdir / f"{name}.err").read_text(errors="replace")

    def stop_platform(self) -> None:
        """The platform stops dead (killed: no last frame, no goodbye)."""
        if self.platform is not None and self.platform.poll() is None:
            self.platform.kill()
            self.platform.wait(timeout=10)

    def stop(self) -> None:
        """SIGTERM to the bridge (it hands an airborne helicopter to its safe action and waits
        for the acknowledgement) and to the platform; killed if they do not end."""
        for p in (self.bridge, self.platform):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in (self.bridge, self.platform):
            if p is None:
                continue
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        for log in self._logs:
            log.close()


def start_sim_heli(
    workdir: Path, speedup: float, home: tuple[float, float, float], deck_port: int
) -> tuple[subprocess.Popen[bytes], str, Watch]:
    """``deckhand sim heli`` on its own: (process, the bridge's vehicle URL, a Watch on its
    second link, listening before the helicopter starts)."""
    bridge_port, watch_port = free_udp_port(), free_udp_port()
    watch = Watch(f"udpin:127.0.0.1:{watch_port}", streams=ONLY_TRUTH)
    with open(workdir / "heli.err", "wb") as log:  # the child keeps its own descriptor
        proc = subprocess.Popen(
            [
                *CLI,
                "sim",
                "heli",
                "--mavlink",
                f"udpout:127.0.0.1:{bridge_port}",
                "--mavlink",
                f"udpout:127.0.0.1:{watch_port}",
                "--home",
                ",".join(f"{x:.7f}" for x in home),
                "--deck-from",
                f"udp:127.0.0.1:{deck_port}",
                "--speedup",
                f"{speedup:g}",
            ],
            stdout=subprocess.DEVNULL,
            stderr=log,
        )
    return proc, f"udp:127.0.0.1:{bridge_port}", watch
