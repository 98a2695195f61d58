"""``deckhand --help`` lists the commands; each has --help; misuse is one line and exit 2."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import pytest

from gcs.cli import COMMANDS

DECKHAND = shutil.which("deckhand") or "deckhand"


def deckhand(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([DECKHAND, *args], capture_output=True, text=True, timeout=120)


def listed_commands() -> list[str]:
    run = deckhand("--help")
    assert run.returncode == 0, run.stderr
    block = run.stdout.split("positional arguments:")[1].split("options:")[0]
    return re.findall(r"^    (\S+)", block, flags=re.MULTILINE)


def present_commands() -> list[str]:
    import importlib.util

    return [n for n, mod in COMMANDS if importlib.util.find_spec(f"gcs.commands.{mod}")]


def test_help_lists_every_command_whose_module_exists() -> None:
    listed = listed_commands()
    assert "decode" in listed
    assert listed == present_commands()


def test_no_command_prints_help_and_exits_2() -> None:
    run = deckhand()
    assert run.returncode == 2
    assert "usage: deckhand" in run.stdout


def test_version() -> None:
    run = deckhand("--version")
    assert run.returncode == 0 and run.stdout.startswith("deckhand ")


@pytest.mark.parametrize("command", present_commands())
def test_every_command_has_help(command: str) -> None:
    run = deckhand(command, "--help")
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith(f"usage: deckhand {command}")
    assert run.stderr == ""


@pytest.mark.parametrize("command", present_commands())
def test_a_wrong_argument_is_one_line_and_exit_2(command: str) -> None:
    run = deckhand(command, "--no-such-option-xyz")
    assert run.returncode == 2, (run.stdout, run.stderr)
    assert run.stderr.count("\n") == 1, run.stderr
    assert "Traceback" not in run.stderr
    # argparse names a missing required argument before an unknown option: either is named.
    named = "--no-such-option-xyz" in run.stderr or "arguments are required" in run.stderr
    assert run.stderr.startswith("deckhand") and "error:" in run.stderr and named, run.stderr


def test_the_wrong_option_is_named() -> None:
    run = deckhand("decode", "capture.bin", "--no-such-option-xyz")
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "--no-such-option-xyz" in run.stderr


def test_an_unknown_command_is_one_line_and_exit_2() -> None:
    run = deckhand("frobnicate")
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "frobnicate" in run.stderr


def loaded_by_help(modules: tuple[str, ...]) -> list[str]:
    probe = (
        "import sys\n"
        "from gcs.cli import build_parser\n"
        "build_parser()\n"
        f"print(','.join(m for m in {modules!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return [m for m in out.stdout.strip().split(",") if m]


def test_help_does_not_load_textual_or_sqlalchemy() -> None:
    """--help imports every command module: heavy imports belong in run()."""
    assert loaded_by_help(("textual", "sqlalchemy")) == []


def test_help_does_not_load_pymavlink_or_numpy() -> None:
    assert loaded_by_help(("pymavlink", "numpy")) == []
