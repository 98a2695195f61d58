"""The data walk from a TARGETS frame to SET_POSITION_TARGET_GLOBAL_INT, measured.

    python benchmarks/data_walk.py [--seconds 120]

Runs the demo (both simulators, the station and the pilot, virtual clock) under a profiler. At
each call that carries the frame's data on its way to the helicopter -- the platform link's
decoder taking a chunk that holds a TARGETS, the station offering that message to a
subscription, the pilot turning it into mission events, guidance accepting it, guidance
computing the set-point, the output guard checking it, its MAVLink encoding, and the socket
write of those bytes -- it takes the project files on the call stack (how the data got there)
and every project file that the call runs (what is done to the data there). The walk is the
union. Side trips that do not carry the data (statistics, alarms, the mission's other checks)
are not on it. Prints each carrying call's files, then the walk.

Not a speed benchmark: a structure figure for docs/design.md ("Layout").
"""

from __future__ import annotations

import argparse
import os
import sys
from types import FrameType
from typing import Any

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
PACKAGES = tuple(os.path.join(ROOT, p) + os.sep for p in ("protocol", "bridge", "gcs"))

#: (file name, function name) of the calls that carry the data.
CARRIERS = {
    ("decoder.py", "feed"),
    ("events.py", "offer"),
    ("pilot.py", "_platform_events"),
    ("targeting.py", "accept"),
    ("targeting.py", "setpoint"),
    ("gates.py", "setpoint_problem"),
    ("mavlink_side.py", "encode_setpoint"),
}


def _rel(path: str) -> str:
    return os.path.relpath(path, ROOT)


def _stack_files(frame: FrameType | None) -> set[str]:
    out = set()
    while frame is not None:
        if frame.f_code.co_filename.startswith(PACKAGES):
            out.add(_rel(frame.f_code.co_filename))
        frame = frame.f_back
    return out


def _carries_targets(key: str, frame: FrameType) -> bool:
    """Only the TARGETS stream's calls (not STATUS, not the vehicle's messages)."""
    if key in ("offer", "_platform_events"):
        event = frame.f_locals.get("event")
        msg = getattr(event, "msg", None)
        return type(event).__name__ == "PlatformMessage" and type(msg).__name__ == "Targets"
    if key == "feed":
        return any("bridge/station/" in f for f in _stack_files(frame))
    return True


class Walk:
    def __init__(self) -> None:
        self.calls: dict[str, set[str]] = {}
        self._inside: FrameType | None = None
        self._key = ""
        self._files: set[str] = set()
        self._encoded = False

    def profile(self, frame: FrameType, event: str, arg: Any) -> None:
        if event == "return" and frame is self._inside:
            self._inside = None
            if self._key.endswith(":feed") and not any(
                type(m).__name__ == "Targets" for m in arg or ()
            ):
                return  # a chunk without a TARGETS frame
            self.calls.setdefault(self._key, set()).update(self._files)
            return
        if event != "call":
            return
        code = frame.f_code
        if not code.co_filename.startswith(PACKAGES):
            if self._encoded and code.co_name == "sendto":
                self.calls.setdefault("socket write", set()).update(_stack_files(frame.f_back))
                self._encoded = False
            if self._inside is not None and code.co_name.startswith("set_position_target_glob"):
                self._encoded = True
            return
        if self._inside is not None:
            self._files.add(_rel(code.co_filename))
            return
        name = (os.path.basename(code.co_filename), code.co_name)
        if name in CARRIERS and _carries_targets(name[1], frame):
            self._inside, self._key = frame, f"{name[0]}:{name[1]}"
            self._files = _stack_files(frame)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0, help="demo time (virtual), s")
    args = ap.parse_args()
    from bridge import clock
    from gcs.demo.run import DemoRun, run_demo
    from gcs.demo.system import DemoOptions

    walk = Walk()
    sys.setprofile(walk.profile)
    try:
        clock.run(run_demo(DemoOptions(), DemoRun(duration_s=args.seconds)), speedup=None)
    finally:
        sys.setprofile(None)
    every: set[str] = set()
    for key, files in sorted(walk.calls.items()):
        print(f"{key}: {len(files)} files")
        every |= files
    print(f"\nthe walk: {len(every)} files")
    for f in sorted(every):
        print("   ", f)


if __name__ == "__main__":
    main()
