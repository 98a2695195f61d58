"""``deckhand bridge`` and ``deckhand sim platform`` as subprocesses, flying a SITL vehicle.

``BridgeRun(tmp, vehicle_url, *bridge_args)`` seeds the database with the simulated platform's
true survey, starts the bridge (its standard error to a file) and the platform simulator
sending to it; ``states()``, ``events(kind)`` read what the bridge recorded; ``stop()`` sends
SIGTERM and waits (then kills whatever is left).
"""

from __future__ import annotations

import contextlib
import json
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

from gcs.storage.db import open_database
from gcs.storage.models_vehicle import SurveyPointRow, SurveyRow
from sim_vehicle.platform.world import PlatformSim
from sim_vehicle.sitl.flight import free_udp_port

SURVEY_ID = 3


def seed_survey(url: str) -> None:
    """A saved survey with the simulated platform's true offsets (what a perfect survey finds)."""
    from sqlalchemy import insert

    offsets = PlatformSim().geometry.survey_offsets()
    engine = open_database(url)
    with engine.begin() as conn:
        row = conn.execute(insert(SurveyRow).values(
            version=1, survey_id=SURVEY_ID, created_at_s=time.time(), heading0_deg=0.0,
            ref_lat_deg=0.0, ref_lon_deg=0.0, ref_alt_m=0.0, ref_spread_m=0.0, ref_n_fixes=1,
        ))  # fmt: skip
        key = row.inserted_primary_key
        assert key is not None
        conn.execute(insert(SurveyPointRow), [
            {"survey_row_id": key[0], "point": i, "lat_deg": 0.0, "lon_deg": 0.0, "alt_m": 0.0,
             "spread_m": 0.0, "n_fixes": 1, "forward_m": f, "right_m": r}
            for i, (f, r) in enumerate(offsets, start=1)
        ])  # fmt: skip
    engine.dispose()


def acks(db: Path, command: int) -> list[dict[str, int]]:
    """The COMMAND_ACKs for ``command`` the bridge recorded from its vehicle, in order."""
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "select fields from vehicle_messages where msg_type = 'COMMAND_ACK' order by id"
        ).fetchall()
    return [a for a in (json.loads(f) for (f,) in rows) if a["command"] == command]


def records(db: Path, *kinds: str) -> list[tuple[str, str, str]]:
    """(kind, name, detail) of the mission's records of ``kinds``, in order."""
    marks = ",".join("?" * len(kinds))
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            f"select kind, detail from events where kind in ({marks}) order by id",
            [f"mission.{k}" for k in kinds],
        ).fetchall()
    return [(k[8:], json.loads(d)["name"], json.loads(d).get("detail", "")) for k, d in rows]


class BridgeRun:
    """The bridge and the platform simulator for one test."""

    def __init__(
        self, tmp: Path, vehicle_url: str, *bridge_args: str, platform_args: tuple[str, ...] = ()
    ) -> None:
        self.db = tmp / "bridge.sqlite"
        self.err_path = tmp / "bridge.err"
        url = f"sqlite:///{self.db}"
        seed_survey(url)
        self.platform_port = free_udp_port()
        cli = [sys.executable, "-m", "gcs.cli"]
        with self.err_path.open("wb") as err:
            self.bridge = subprocess.Popen(
                [*cli, "bridge", "--platform", f"udp:127.0.0.1:{self.platform_port}",
                 "--vehicle", vehicle_url, "--flavor", "px4", "--db", url, "--start",
                 *bridge_args],
                stderr=err, stdout=subprocess.DEVNULL,
            )  # fmt: skip
        self.platform = subprocess.Popen(
            [*cli, "sim", "platform", "--gs", f"udpout:127.0.0.1:{self.platform_port}",
             *platform_args],
            stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
        )  # fmt: skip

    def err(self) -> str:
        return self.err_path.read_text(errors="replace")

    def _rows(self, kind: str) -> list[dict[str, str]]:
        try:
            with sqlite3.connect(self.db) as conn:
                rows = conn.execute(
                    "select detail from events where kind = ? order by id", (kind,)
                ).fetchall()
        except sqlite3.OperationalError:  # the bridge has not made its tables yet
            return []
        return [json.loads(d) for (d,) in rows]

    def states(self) -> list[str]:
        return [r["name"] for r in self._rows("mission.state")]

    def events(self, kind: str) -> list[str]:
        """``mission.alarm`` or ``mission.info`` records as ``name: detail``."""
        return [f"{r['name']}: {r.get('detail', '')}" for r in self._rows(kind)]

    def alive(self) -> bool:
        return self.bridge.poll() is None

    def stop_platform(self) -> None:
        _end(self.platform)

    def stop(self) -> int:
        """SIGTERM to the bridge; its exit status."""
        if self.bridge.poll() is None:
            self.bridge.send_signal(signal.SIGTERM)
        _end(self.bridge, grace_s=20, signalled=True)
        _end(self.platform)
        return self.bridge.returncode


def _end(p: subprocess.Popen[bytes], grace_s: float = 5.0, signalled: bool = False) -> None:
    """SIGTERM (unless sent already: a second one cuts its shutdown short), then SIGKILL."""
    if p.poll() is None and not signalled:
        p.terminate()
    with contextlib.suppress(subprocess.TimeoutExpired):
        p.wait(timeout=grace_s)
    if p.poll() is None:
        p.kill()
        p.wait(timeout=10)
