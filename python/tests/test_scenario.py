"""Scenarios from Python: the command line's checks and messages."""

from __future__ import annotations

import pytest

import coverage_swarm as cs

from conftest import ROOT, swarm


def test_the_paper_scenario_and_its_fields():
    s = cs.Scenario.paper()
    assert s.robot_count == 6
    assert s.dt == pytest.approx(0.033)
    assert s.model == "unicycle"
    assert s.law == "min_energy"
    assert s.initial_poses.shape == (6, 3)
    assert s == cs.Scenario.load(ROOT / "configs" / "paper.toml")
    assert s.to_dict()["dynamics"]["model"] == "unicycle"


def test_with_set_takes_the_keys_of_set():
    s = cs.Scenario.paper().with_set(
        {"law.kind": "lloyd", "time.duration": 5, "dynamics.max_turn_rate": None}
    )
    assert s.law == "lloyd"
    assert s.steps == cs.Scenario.paper().with_set(["time.duration=5"]).steps
    assert cs.Scenario.from_toml(s.to_toml()) == s


def test_a_bad_field_raises_the_command_lines_message(tmp_path):
    text = (ROOT / "configs" / "paper.toml").read_text().replace("dt = 0.033", "dt = -1.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    cli = swarm("compare", "--scenario", str(bad), "--no-plots", check=False)
    assert cli.returncode == 2
    with pytest.raises(ValueError) as e:
        cs.Scenario.load(bad)
    assert str(e.value) in cli.stderr
    assert "time.dt" in str(e.value)


def test_a_bad_override_names_itself():
    with pytest.raises(ValueError, match=r'--set law.kind="no_such_law": unknown variant'):
        cs.Scenario.paper().with_set({"law.kind": "no_such_law"})
    with pytest.raises(ValueError, match="no_such_table"):
        cs.Scenario.paper().with_set({"no_such_table.x": 1})


def test_the_density_is_the_scenarios():
    s = cs.Scenario.paper()
    phi = s.density([[0.0, 0.0], [1.0, 0.5]], t=3.0)
    assert phi.shape == (2,) and (phi > 0).all()
    with pytest.raises(ValueError, match=r"shape \(m, 2\)"):
        s.density([1.0, 2.0, 3.0])
