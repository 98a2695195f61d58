"""Start ArduPilot's traditional-helicopter SITL (``arducopter-heli``) on a free instance.

``start(workdir, speedup, home)`` runs it from the calling process (it exits when its parent
does: the SITL folder's README) in ``workdir``, as ``--model heli -w --speedup N --defaults
copter-heli.parm,gripper.parm -I INSTANCE`` with its home at the simulated platform's take-off
point, and returns once its SERIAL0 (TCP 5760 + 10*INSTANCE) listens. The instance is one no
other caller holds (a lock file per instance) whose ports are free, so runs go side by side.
``Sitl.stop`` kills it, waits and gives the instance back.

The folder is beside the repository (``../shared/sitl``, where CI has it) or
``$DECKHAND_SITL_DIR``; ``BINARY.is_file()`` says whether it is there.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from sim_vehicle.platform.courses import build_course
from sim_vehicle.platform.world import PlatformSim

REPO = Path(__file__).resolve().parents[2]
SITL_DIR = Path(os.environ.get("DECKHAND_SITL_DIR") or REPO.parent / "shared" / "sitl")
BINARY = SITL_DIR / "arducopter-heli"
INSTANCES = range(10, 90)  # 5860..6653: clear of a SITL a user runs by hand on instance 0
START_TIMEOUT_S = 30.0


@dataclass
class Sitl:
    """One running SITL: its instance, its ports, its process and its output file."""

    instance: int
    speedup: float
    home: tuple[float, float, float]
    proc: subprocess.Popen[bytes]
    output: Path
    lock: IO[str] | None = None
    out: IO[bytes] | None = None

    @property
    def url(self) -> str:
        """SERIAL0, the port a ground station (the bridge) connects to."""
        return f"tcp:127.0.0.1:{5760 + 10 * self.instance}"

    @property
    def watch_url(self) -> str:
        """SERIAL1: a second MAVLink port, for a test to read the SITL's own telemetry. It
        listens only once SERIAL0 has a client: call ``await_serial1`` first."""
        return f"tcp:127.0.0.1:{5762 + 10 * self.instance}"

    def await_serial1(self) -> None:
        await_listening(self, 5762 + 10 * self.instance)

    def stop(self) -> None:
        """Kill it (if still running), wait for it and give its instance back."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        for f in (self.out, self.lock):
            if f is not None:
                f.close()


def await_listening(s: Sitl, port: int) -> None:
    """Until ``port`` listens; fails if the SITL exits or takes longer than START_TIMEOUT_S."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while not _listening(port):
        if s.proc.poll() is not None:
            raise RuntimeError(f"the SITL exited: {s.output.read_text(errors='replace')}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"the SITL's port {port} never listened")
        time.sleep(0.05)


def platform_home(course: str = "line") -> tuple[float, float, float]:
    """The simulated platform's take-off point (lat, lon, ground altitude), as ``deckhand sim
    platform --course COURSE`` puts it in STATUS."""
    sim = PlatformSim(course=build_course(course))
    lat, lon = sim.latlon(*sim.takeoff_ne_m)
    return lat, lon, sim.geometry.ground_alt_m


def start(workdir: Path, speedup: float, home: tuple[float, float, float] | None = None) -> Sitl:
    """A fresh SITL in ``workdir`` (created), its SERIAL0 listening."""
    instance, lock = _claim_instance()
    home = home or platform_home()
    workdir.mkdir(parents=True, exist_ok=True)
    output = workdir / "sitl.out"
    out = open(output, "wb")  # noqa: SIM115
    defaults = f"{SITL_DIR / 'copter-heli.parm'},{SITL_DIR / 'gripper.parm'}"
    cmd = [str(BINARY), "--model", "heli", "--speedup", f"{speedup:g}", "-w",
           "--home", f"{home[0]:.7f},{home[1]:.7f},{home[2]:g},0",
           "--defaults", defaults, "-I", str(instance)]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=workdir, stdout=out, stderr=subprocess.STDOUT)
    s = Sitl(instance, speedup, home, proc, output, lock, out)
    try:
        await_listening(s, _ports(instance)[0])
    except BaseException:
        s.stop()
        raise
    return s


def _ports(instance: int) -> tuple[int, ...]:
    return tuple(5760 + 10 * instance + k for k in (0, 2, 3))


def _free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def _listening(port: int) -> bool:
    """Whether a TCP socket listens on ``port`` (/proc/net/tcp, without connecting: the first
    connection to SERIAL0 starts the SITL's clock)."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with contextlib.suppress(OSError), open(table) as f:
            for line in f.readlines()[1:]:
                fields = line.split()
                if fields[3] == "0A" and int(fields[1].rsplit(":", 1)[1], 16) == port:
                    return True
    return False


def _claim_instance() -> tuple[int, IO[str]]:
    """An instance no other caller holds (its lock file taken) with all its ports free."""
    for instance in INSTANCES:
        lock = open(Path(tempfile.gettempdir()) / f"deckhand-sitl-{instance}.lock", "w")  # noqa: SIM115
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        if all(_free(p) for p in _ports(instance)):
            return instance, lock
        lock.close()
    raise RuntimeError(f"no free SITL instance in {INSTANCES}")
