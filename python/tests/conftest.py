"""Shared helpers: the built `cropdust` binary (the CLI the bindings are checked against)."""

import csv
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ERROR_PREFIX = "cropdust: error: "


def _binary() -> Path:
    env = os.environ.get("CROPDUST_BIN")
    if env:
        return Path(env)
    exe = REPO / "target" / "release" / "cropdust"
    if not exe.exists():
        # Build it as the README does (shares the extension's release build of the host crate).
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "cropdust-host", "--bin", "cropdust"],
            cwd=REPO,
            check=True,
        )
    return exe


class Cli:
    """Runs the `cropdust` binary."""

    def __init__(self, exe: Path):
        self.exe = exe

    def run(self, *args, cwd=None) -> subprocess.CompletedProcess:
        return subprocess.run(
            [str(self.exe), *map(str, args)], capture_output=True, text=True, cwd=cwd
        )

    def ok(self, *args, cwd=None) -> str:
        """Standard output of a run that must succeed."""
        p = self.run(*args, cwd=cwd)
        assert p.returncode == 0, p.stderr
        return p.stdout

    def json(self, *args, cwd=None):
        return json.loads(self.ok(*args, cwd=cwd))

    def error(self, *args, cwd=None) -> str:
        """The one-line message of a run that must fail with exit code 2."""
        p = self.run(*args, cwd=cwd)
        assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1, p.stderr
        assert lines[0].startswith(ERROR_PREFIX), lines[0]
        return lines[0][len(ERROR_PREFIX) :]


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli(_binary())


def read_csv(path) -> list:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_csv_text(text: str) -> list:
    return list(csv.DictReader(io.StringIO(text)))


def write_designs_csv(path, names, rows) -> None:
    """Designs as the CSV `cropdust batch` reads, each number as its shortest repr."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for r in rows:
            w.writerow([repr(float(x)) for x in r])


def python() -> str:
    return sys.executable
