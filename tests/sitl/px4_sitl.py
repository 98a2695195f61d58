"""PX4 SITL with SIH (../shared/px4-sitl) for tests: one instance, its offboard link, its truth.

``px4_sitl_dir()`` finds the package (``DECKHAND_PX4_SITL_DIR``, else ``shared/px4-sitl``
beside the repository; None where it is absent). ``Px4Sitl(package, scratch)`` picks a free
instance i (UDP 14540+i, 14580+i, 18570+i, 19410+i and 19450+i free, no /tmp/px4_lock-i), and
``start(home)`` runs ``run.sh SCRATCH i`` with PX4_HOME_LAT/LON/ALT, PX4's log to a file in
the scratch folder. The vehicle is reached on its offboard link: PX4 sends to 127.0.0.1:14540+i
and answers the first peer it hears there, so a client listens on ``udp:127.0.0.1:14540+i``
(deckhand's link URL) or ``udpin://127.0.0.1:14540+i`` (MAVSDK's). ``GroundTruth`` reads SIH's
HIL_STATE_QUATERNION (about 25 Hz) from UDP 19410+i. ``stop()`` asks ``px4-shutdown``, then
SIGTERM, then kills, and removes PX4's /tmp/px4-sock-i and /tmp/px4_lock-i.

The package's ``bin/px4-*`` module commands are symbolic links to ``px4`` in PX4's build; where
they arrive as plain files holding the word ``px4`` (a copy that flattened the links) PX4's
start-up script cannot run them, so ``start`` links them again in a folder of its own.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import development as dialect

from sim_vehicle.platform.world import PlatformSim

REPO = Path(__file__).resolve().parents[2]
ENV_DIR = "DECKHAND_PX4_SITL_DIR"
PORT_BASES = (14540, 14580, 18570, 19410, 19450)
MAX_INSTANCE = 9  # from 10 on, PX4 sends every offboard link to 14549


def px4_sitl_dir() -> Path | None:
    """The PX4 SITL package, or None where it is absent."""
    given = os.environ.get(ENV_DIR)
    folder = Path(given) if given else REPO.parent / "shared" / "px4-sitl"
    return folder if (folder / "run.sh").is_file() else None


def udp_port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def instance_free(i: int) -> bool:
    if Path(f"/tmp/px4_lock-{i}").exists() or Path(f"/tmp/px4-sock-{i}").exists():
        return False
    return all(udp_port_free(base + i) for base in PORT_BASES)


def free_instance(first: int = 1) -> int:
    for i in range(first, MAX_INSTANCE + 1):
        if instance_free(i):
            return i
    raise RuntimeError(f"no free PX4 instance in {first}-{MAX_INSTANCE} (ports or lock files)")


def runnable_package(package: Path, scratch: Path) -> Path:
    """``package``, or a folder of links to it whose module commands PX4 can execute."""
    probe = package / "bin" / "px4-param"
    if os.access(probe, os.X_OK):
        return package
    shim = scratch / "px4-package"
    (shim / "bin").mkdir(parents=True, exist_ok=True)
    for name in ("run.sh", "etc"):
        with contextlib.suppress(FileExistsError):
            (shim / name).symlink_to(package / name)
    for f in (package / "bin").iterdir():
        target = package / "bin" / "px4" if f.read_bytes()[:4] == b"px4" else f
        with contextlib.suppress(FileExistsError):
            (shim / "bin" / f.name).symlink_to(target)
    return shim


@dataclass(frozen=True, slots=True)
class Truth:
    """One HIL_STATE_QUATERNION: SIH's true position (degrees, metres AMSL) and when it arrived
    (``t``, the monotonic clock: SIH leaves time_usec 0)."""

    t: float
    lat_deg: float
    lon_deg: float
    alt_m: float


class UdpReader:
    """MAVLink datagrams on a loopback UDP port, parsed on a thread; each message goes to
    ``take(msg, t)`` with ``t`` its arrival on the monotonic clock; ``close`` ends it."""

    def __init__(self, port: int, name: str) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self._mav = dialect.MAVLink(None)
        self._mav.robust_parsing = True
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, name=name, daemon=True)
        self._thread.start()

    def take(self, msg: Any, t: float) -> None:
        raise NotImplementedError

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            for msg in self._parse(data):
                self.take(msg, time.monotonic())

    def _parse(self, data: bytes) -> list[Any]:
        try:
            return self._mav.parse_buffer(data) or []
        except Exception:  # a message pymavlink cannot decode: not one we read
            return []

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.sock.close()


class GroundTruth(UdpReader):
    """SIH's true state from UDP 19410+i, read on a thread; ``latest`` and ``samples``."""

    def __init__(self, port: int) -> None:
        self.samples: list[Truth] = []
        super().__init__(port, "px4-truth")

    def take(self, msg: Any, t: float) -> None:
        if msg.get_type() == "HIL_STATE_QUATERNION":
            self.samples.append(Truth(t, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0))

    @property
    def latest(self) -> Truth | None:
        return self.samples[-1] if self.samples else None


class Px4Sitl:
    """One PX4 SITL instance in ``scratch``; ``start`` then ``stop`` (always)."""

    def __init__(self, package: Path, scratch: Path, instance: int | None = None) -> None:
        self.instance = free_instance() if instance is None else instance
        self.package = runnable_package(package, scratch)
        self.scratch = scratch
        self.workdir = scratch / f"px4-{self.instance}"
        self.log_path = scratch / f"px4-{self.instance}.log"
        self.proc: subprocess.Popen[bytes] | None = None
        self.truth: GroundTruth | None = None

    @property
    def sysid(self) -> int:
        return 1 + self.instance

    @property
    def offboard_port(self) -> int:
        return 14540 + self.instance

    @property
    def vehicle_url(self) -> str:
        """deckhand's link URL for the offboard link (a listener PX4 sends to)."""
        return f"udp:127.0.0.1:{self.offboard_port}"

    def start(self, home: tuple[float, float, float], **env: str) -> None:
        """Run PX4 with its home at ``home`` (lat, lon, alt AMSL); its truth is read at once."""
        self.truth = GroundTruth(19410 + self.instance)
        lat, lon, alt = home
        environ = {**os.environ, "PX4_HOME_LAT": f"{lat:.9f}", "PX4_HOME_LON": f"{lon:.9f}",
                   "PX4_HOME_ALT": f"{alt:.3f}", **env}  # fmt: skip
        with self.log_path.open("wb") as log:
            self.proc = subprocess.Popen(
                [str(self.package / "run.sh"), str(self.workdir), str(self.instance)],
                stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=environ,
                start_new_session=True,
            )  # fmt: skip

    def run(self, module: str, *args: str, timeout_s: float = 20.0) -> str:
        """``bin/px4-MODULE --instance i ARGS`` (e.g. ``param set NAME VALUE``) once PX4 takes
        commands, retried until it does; its output."""
        cmd = [str(self.package / "bin" / f"px4-{module}"), "--instance", str(self.instance), *args]
        deadline = time.monotonic() + timeout_s
        while True:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=10, cwd=self.scratch)
            if done.returncode == 0 or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        assert done.returncode == 0, f"px4-{module} {args}: {done.stdout}{done.stderr}"
        return done.stdout

    def log(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    def stop(self) -> None:
        """PX4 stopped (shutdown, SIGTERM, kill: each given time) and its /tmp files removed."""
        p = self.proc
        if p is not None and p.poll() is None:
            shutdown = self.package / "bin" / "px4-shutdown"
            with contextlib.suppress(OSError, subprocess.TimeoutExpired):
                subprocess.run([str(shutdown), "--instance", str(self.instance)],
                               capture_output=True, timeout=10, cwd=self.scratch)  # fmt: skip
            _end(p)
        if p is not None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(p.pid, signal.SIGKILL)  # what PX4 started (its rcS shell, clients)
        if self.truth is not None:
            self.truth.close()
        for path in (f"/tmp/px4-sock-{self.instance}", f"/tmp/px4_lock-{self.instance}"):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(path)


def _end(p: subprocess.Popen[bytes]) -> None:
    for sig in (None, signal.SIGTERM, signal.SIGKILL):
        if sig is not None and p.poll() is None:
            p.send_signal(sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            p.wait(timeout=10)
            return


def platform_takeoff_point() -> tuple[float, float, float]:
    """Where ``deckhand sim platform`` (default course) puts the helicopter's take-off point."""
    sim = PlatformSim()
    lat, lon = sim.latlon(*sim.takeoff_ne_m)
    return lat, lon, sim.geometry.ground_alt_m
