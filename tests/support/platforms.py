"""Helpers of the platform tests (tests/platforms): the platforms each .fmu carries, Wine."""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

# Every platform each .fmu carries (packaging/src/platform.rs), and its binary's extension.
PLATFORMS = {"linux64": "so", "linux32": "so", "win64": "dll", "win32": "dll", "darwin64": "dylib"}
# Debian installs wine64 outside PATH.
WINE64 = Path("/usr/lib/wine/wine64")


def tool(name: str) -> str:
    """The path of a program on PATH; a missing one fails the test, naming who installs it."""
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is not installed (tests/run.sh installs it on Debian)", pytrace=False)
    return path


@dataclass(frozen=True)
class Wine:
    """A Wine prefix; `run` runs a Windows program in it."""

    prefix: Path
    env: dict[str, str]

    def command(self, exe: Path | str, *args: str) -> list[str]:
        return [str(WINE64), str(exe), *args]

    def run(self, exe: Path | str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
        return subprocess.run(self.command(exe, *args), env=self.env, capture_output=True, text=True,
                              timeout=timeout)


def windows_path(path: Path) -> str:
    """A Linux path as Wine's Z: drive shows it."""
    return "Z:" + str(path).replace("/", "\\")
