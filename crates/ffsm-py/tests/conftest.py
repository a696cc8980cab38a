# Shared fixtures of the ffsm Python tests: the repository root, the `ffsm` CLI binary the values are compared with, and a helper that runs it.
import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
ROBOTS = ROOT / "robots"


def cli_path() -> pathlib.Path:
    """The `ffsm` binary: $FFSM_CLI, else target/release/ffsm (built by `cargo build --release -p ffsm-cli`)."""
    return pathlib.Path(os.environ.get("FFSM_CLI", ROOT / "target" / "release" / "ffsm"))


@pytest.fixture(scope="session")
def cli():
    """Runs `ffsm ARGS...` in the repository root; returns the CompletedProcess (text)."""
    exe = cli_path()
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: run `cargo build --release -p ffsm-cli` first (or set FFSM_CLI)")

    def run(*args, check=True):
        r = subprocess.run([str(exe), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"ffsm {' '.join(map(str, args))} exited {r.returncode}: {r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Runs `ffsm ARGS... --json` and parses its standard output."""

    def run(*args):
        return json.loads(cli(*args, "--json").stdout)

    return run


def assert_close(actual, expected, name, rtol=1e-12):
    """Entry by entry within rtol of the larger of the entry and the array's largest entry
    (relative to the array's scale, so rounding-level zeros compare), shapes equal."""
    import numpy as np

    a = np.asarray(actual, dtype=float)
    e = np.asarray(expected, dtype=float)
    assert a.shape == e.shape, f"{name}: shape {a.shape}, expected {e.shape}"
    scale = max(float(np.max(np.abs(e))) if e.size else 0.0, 1e-300)
    err = float(np.max(np.abs(a - e))) / scale if e.size else 0.0
    assert err <= rtol, f"{name}: max relative difference {err:.3e} > {rtol:.0e}"
