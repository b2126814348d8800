"""Shared fixtures: the `qov` command line the results are compared with.

The CLI is found as $QOV_BIN, else the workspace's target/debug/qov or target/release/qov, else `qov` on
PATH. Without it the comparisons are skipped, unless QOV_REQUIRE_TOOLS=1 (as in CI), where they fail.
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _find_cli():
    if os.environ.get("QOV_BIN"):
        return os.environ["QOV_BIN"]
    for profile in ("debug", "release"):
        candidate = ROOT / "target" / profile / "qov"
        if candidate.is_file():
            return str(candidate)
    return shutil.which("qov")


@pytest.fixture(scope="module")
def cli():
    path = _find_cli()
    if path is None:
        if os.environ.get("QOV_REQUIRE_TOOLS") == "1":
            pytest.fail("the qov command line is needed (QOV_REQUIRE_TOOLS=1): build it with `cargo build -p qov-cli`")
        pytest.skip("no qov command line (set QOV_BIN, or `cargo build -p qov-cli`)")

    def run(*args, check=True):
        result = subprocess.run([path, *map(str, args)], capture_output=True, text=True, stdin=subprocess.DEVNULL)
        if check and result.returncode != 0:
            raise AssertionError(f"qov {' '.join(map(str, args))} failed:\n{result.stderr}")
        return result

    return run


def require(module):
    """Imports `module`, skipping the test without it (failing it with QOV_REQUIRE_TOOLS=1)."""
    if os.environ.get("QOV_REQUIRE_TOOLS") == "1":
        return __import__(module)
    return pytest.importorskip(module)


def read_csv_exact(path, index):
    """A CSV of numbers as a DataFrame, each cell parsed by Python's float() (correctly rounded, so a
    number the CLI printed with Rust's shortest round-trip form reads back bit for bit)."""
    import csv

    import pandas as pd

    with open(path, newline="") as f:
        rows = [row for row in csv.reader(f) if row and not row[0].startswith("#")]
    header, body = rows[0], rows[1:]
    data = {name: [float(r[j]) if r[j] != "" else float("nan") for r in body] for j, name in enumerate(header)}
    return pd.DataFrame(data).set_index(index)
