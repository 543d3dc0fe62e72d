"""The examples a researcher runs first: each runs (cut short) and writes its figure."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import ROOT

pytest.importorskip("matplotlib")

EXAMPLES = [
    ("paper_comparison.py", ["--duration", "1"]),
    ("python_law.py", ["--duration", "1"]),
    ("env_policy.py", ["--duration", "1"]),
    ("expert_rollouts.py", ["--duration", "0.5", "--episodes", "2"]),
]


@pytest.mark.parametrize("name,args", EXAMPLES)
def test_the_example_runs_and_writes_its_figure(tmp_path, name, args):
    stem = name.removesuffix(".py")
    out = tmp_path / (f"{stem}.npz" if stem == "expert_rollouts" else f"{stem}.png")
    r = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / name), *args, "--out", str(out)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    assert out.exists()
    if stem == "expert_rollouts":
        assert out.with_suffix(".png").exists()
