"""The README's test command installs what the tests need, and the test extra stays lean.

MAVProxy's package requires VTK, OpenCV and matplotlib (its 3D map: a 1.6 GB venv instead of
a few hundred MB), so the test extra leaves MAVProxy out and the README's command installs it
with ``--no-deps``; the extra carries what its headless use needs instead.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
CI = (ROOT / ".ci" / "run").read_text()
EXTRA = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
#: What ``mavproxy.py --non-interactive`` with its default modules imports beyond deckhand's
#: own dependencies: its light requirements (defusedxml, pynmeagps) and Pillow, which its
#: default ``adsb`` module imports ("Failed to load module: No module named 'PIL'" without).
HEADLESS_NEEDS = ("defusedxml", "pynmeagps", "pillow")
HEAVY = ("mavproxy", "vtk", "opencv-python", "matplotlib", "quantized-mesh-tile")


def _names(requirements: list[str]) -> set[str]:
    return {re.split(r"[<>=!\[;~ ]", r, maxsplit=1)[0].lower() for r in requirements}


def _test_command() -> str:
    (command,) = re.findall(r"^    (pip install -e '\.\[test\]'.*)$", README, re.MULTILINE)
    return command


def test_the_test_extra_has_mavproxys_headless_needs_not_its_map() -> None:
    names = _names(EXTRA["test"])
    assert not names & set(HEAVY), names & set(HEAVY)
    assert set(HEADLESS_NEEDS) <= names


def test_the_readme_installs_mavproxy_without_its_requirements() -> None:
    command = _test_command()
    assert "pip install --no-deps 'mavproxy>=1.8.70'" in command
    assert command.endswith("python3 -m pytest")  # no marker left out: slow tests run too


def test_ci_runs_the_readmes_test_command() -> None:
    ci = CI.replace("python3 -m pip install -q", "pip install")
    assert _test_command() in ci
