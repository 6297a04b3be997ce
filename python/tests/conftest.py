"""Shared fixtures: the repository, the `seaice` CLI the bindings are compared with, CSV reading.

The CLI is `$SEAICE_BIN`, else `target/release/seaice` of the repository (built by
`cargo build --release` if it is missing)."""

import csv
import math
import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def seaice_bin() -> Path:
    env = os.environ.get("SEAICE_BIN")
    if env:
        return Path(env)
    exe = REPO / "target" / "release" / "seaice"
    if not exe.exists():
        cargo = shutil.which("cargo") or str(Path.home() / ".cargo" / "bin" / "cargo")
        subprocess.run([cargo, "build", "--release", "--bin", "seaice"], cwd=REPO, check=True)
    assert exe.exists(), f"no seaice CLI at {exe}: build it with `cargo build --release`"
    return exe


@pytest.fixture(scope="session")
def cli(seaice_bin):
    """Runs the CLI; returns the CompletedProcess (stdout, stderr as text)."""

    def run(*args, cwd=None, ok=True):
        p = subprocess.run([str(seaice_bin), *map(str, args)], cwd=cwd, capture_output=True,
                           text=True)
        if ok and p.returncode != 0:
            raise AssertionError(f"seaice {' '.join(map(str, args))} failed: {p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def cli_error(cli):
    """The CLI's one-line message for a failing command (what follows `error: `)."""

    def err(*args, cwd=None):
        p = cli(*args, cwd=cwd, ok=False)
        assert p.returncode == 1, (p.returncode, p.stderr)
        lines = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
        assert len(lines) == 1, p.stderr
        return lines[0][len("error: "):]

    return err


def read_csv(path):
    """A CSV of the CLI as {column: [float]} (empty fields NaN)."""
    with open(path) as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    return {h: [float(r[k]) if r[k] else math.nan for r in rows] for k, h in enumerate(header)}


def same(a, b):
    """Bitwise equality of two float sequences (NaN equal to NaN)."""
    a, b = list(map(float, a)), list(map(float, b))
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y))
                                    for x, y in zip(a, b))
