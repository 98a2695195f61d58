"""The daemon, the bridge, the pilot and the simulators never load Textual (only the console)."""

from __future__ import annotations

import subprocess

MODULES = (
    "gcs.commands.log", "gcs.commands.bridge", "gcs.commands.demo", "gcs.commands.sim",
    "bridge.pilot.pilot", "bridge.pilot.snapshot", "gcs.demo.run", "gcs.demo.system",
    "gcs.runtime.recording", "gcs.demo.tracking", "gcs.recorder", "sim_vehicle.heli.runner",
    "sim_vehicle.platform.runner", "sim_vehicle.heli.cli_run", "sim_vehicle.platform.cli_run",
    "gcs.commands.survey", "gcs.survey.service", "gcs.survey.headless",
    "gcs.runtime.core", "gcs.runtime.headless", "gcs.runtime.options",
)  # fmt: skip


def test_headless_modules_do_not_import_textual(python_exe: str) -> None:
    code = (
        "import importlib, sys\n"
        f"for m in {MODULES!r}: importlib.import_module(m)\n"
        "import gcs.cli\n"
        "gcs.cli.build_parser()\n"
        "bad = sorted(m for m in sys.modules if m == 'textual' or m.startswith('textual.'))\n"
        "print(len(bad), bad[:5])\n"
    )
    out = subprocess.run(
        [python_exe, "-c", code], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    assert out.startswith("0 "), out


def test_the_check_can_fail(python_exe: str) -> None:
    """The console does load Textual, so the test above would see it."""
    code = "import sys, gcs.console.app; print('textual' in sys.modules)"
    out = subprocess.run([python_exe, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "True", out.stderr
