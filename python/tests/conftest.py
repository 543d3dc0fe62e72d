"""What the tests share: the workspace's binaries, scenarios cut short, runs of the command line."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def bin_dir() -> Path:
    """Where `cargo build --workspace --bins` put swarm, sim-world and robot-node."""
    if os.environ.get("COVERAGE_BIN_DIR"):
        return Path(os.environ["COVERAGE_BIN_DIR"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "debug"


def binary(name: str) -> Path:
    p = bin_dir() / name
    if not p.exists():
        pytest.fail(f"{p} is not built: run `cargo build --workspace --bins` (scripts/test does)")
    return p


def swarm(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Runs the `swarm` command line; its output as text."""
    r = subprocess.run(
        [str(binary("swarm")), *args], capture_output=True, text=True, timeout=600
    )
    if check and r.returncode != 0:
        raise AssertionError(f"swarm {' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r


def cut(name: str, tmp_path: Path, seconds: float, law: str = "") -> Path:
    """`configs/NAME` cut to `seconds` (and its law set), written under `tmp_path`."""
    text = (ROOT / "configs" / name).read_text()
    import re

    text = re.sub(r"(?m)^duration = .*$", f"duration = {seconds}", text, count=1)
    if law:
        text = re.sub(r'(?m)^kind = "[a-z_]+"$', f'kind = "{law}"', text, count=1)
    p = tmp_path / name
    p.write_text(text)
    return p


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def python() -> str:
    return sys.executable
