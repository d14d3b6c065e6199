"""Shared fixtures: the `helplab` command line the parity tests compare against."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def helplab_cli():
    """A function running `helplab ARGS...`, returning the CompletedProcess (text)."""
    binary = pathlib.Path(os.environ.get("HELPLAB_BIN", REPO / "target" / "release" / "helplab"))
    if not binary.exists():
        pytest.fail(f"{binary} is missing: build it with `cargo build --release -p helplab` or set HELPLAB_BIN")

    def run(*args, check=True):
        result = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if check and result.returncode != 0:
            raise AssertionError(f"helplab {' '.join(map(str, args))} failed: {result.stderr}")
        return result

    return run
