"""``deckhand bridge --signing-key`` against ``deckhand sim heli --signing-key`` (processes).

With the right key the helicopter is heard and obeys (the preflight stops waiting for its
heartbeat, and for its position, which it streams only once our signed requests are taken);
with another key the bridge prints the one line an operator needs, ``deckhand bridge:
signing: the vehicle's signature does not match our key ...``, and the mission never hears
the helicopter. No platform runs: the preflight waits for it, which is all these runs need.
"""

from __future__ import annotations

import signal
import socket
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(90)
WORD = "Zr8qkW3n_passphrase-for-the-test-only-0123"


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def run_bridge(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[bytes]], our_key: str,
    until: Callable[[str], bool],
) -> str:  # fmt: skip
    """The bridge (signed with the word ``our_key``) and the signing sim heli; its stderr."""
    sim_key, bridge_key = tmp_path / "heli.key", tmp_path / "ours.key"
    sim_key.write_text(WORD + "\n")
    bridge_key.write_text(our_key + "\n")
    vport = free_udp_port()
    log = tmp_path / "bridge.err"
    cli = [python_exe, "-m", "gcs.cli"]
    with log.open("wb") as err:
        bridge = subprocess.Popen(
            [*cli, "bridge", "--platform", f"udp:127.0.0.1:{free_udp_port()}", "--vehicle",
             f"udp:127.0.0.1:{vport}", "--mode", "guided", "--db",
             f"sqlite:///{tmp_path / 'b.sqlite'}", "--start", "--signing-key", str(bridge_key)],
            stderr=err, stdout=subprocess.DEVNULL,
        )  # fmt: skip
    procs.append(bridge)
    procs.append(subprocess.Popen(
        [*cli, "sim", "heli", "--mavlink", f"udpout:127.0.0.1:{vport}",
         "--signing-key", str(sim_key)], stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
    ))  # fmt: skip
    deadline = time.monotonic() + 45
    while not until(log.read_text()) and time.monotonic() < deadline:
        assert bridge.poll() is None, log.read_text()
        time.sleep(0.2)
    bridge.send_signal(signal.SIGTERM)
    bridge.wait(timeout=20)
    assert bridge.returncode == 0, log.read_text()
    return log.read_text()


def waiting_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if "preflight waiting" in line]


def heard(text: str) -> bool:
    """Its heartbeat arrives, and its position: streams it sends only when our (signed)
    SET_MESSAGE_INTERVAL commands are accepted."""
    lines = waiting_lines(text)
    return bool(lines) and not any(
        p in lines[-1] for p in ("no vehicle heartbeat", "no vehicle position")
    )


def test_bridge_with_the_right_key_hears_the_helicopter(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[bytes]]
) -> None:
    text = run_bridge(tmp_path, python_exe, procs, WORD, heard)
    assert heard(text), text
    assert "deckhand bridge: signing:" not in text


def test_bridge_with_another_key_says_so_in_one_line(
    tmp_path: Path, python_exe: str, procs: list[subprocess.Popen[bytes]]
) -> None:
    text = run_bridge(tmp_path, python_exe, procs, "another-word", lambda t: "signing:" in t)
    (line,) = [ln for ln in text.splitlines() if ln.startswith("deckhand bridge: signing:")]
    assert line == ("deckhand bridge: signing: the vehicle's signature does not match our key: "
                    "check --signing-key")  # fmt: skip
    assert all("no vehicle heartbeat" in ln for ln in waiting_lines(text))
