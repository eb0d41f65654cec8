"""Shared fixtures: the repository root and the `blindfold` CLI, built from this checkout."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def blindfold_cli():
    """Path of the `blindfold` binary: $BLINDFOLD_BIN, else `cargo build --release -p blindfold` of this checkout
    (a no-op when it is up to date, so a stale binary is never used)."""
    explicit = os.environ.get("BLINDFOLD_BIN")
    if explicit:
        return Path(explicit)
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not available to build the blindfold CLI (set BLINDFOLD_BIN)")
    subprocess.run(
        [cargo, "build", "--release", "--locked", "--quiet", "-p", "blindfold"], cwd=REPO, check=True
    )
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    if not target.is_absolute():
        target = REPO / target
    return target / "release" / "blindfold"


def run_cli(cli, *args, check=True):
    return subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, check=check)
