"""The in-process run stepped from Python against `swarm compare` and `swarm snapshot`."""

from __future__ import annotations

import json

import numpy as np
import pytest

import coverage_swarm as cs
from coverage_swarm.laws import lloyd

from conftest import ROOT, cut, swarm


@pytest.mark.parametrize("config,law", [("paper.toml", "min_energy"), ("obstacles.toml", "")])
def test_a_run_stepped_from_python_writes_swarm_compares_files_byte_for_byte(
    tmp_path, config, law
):
    path = ROOT / "configs" / config
    scenario = cs.Scenario.load(path)
    law = law or scenario.law
    out = tmp_path / "compare"
    swarm("compare", "--scenario", str(path), "--laws", law, "--poses", "--no-plots", "--out", str(out))
    sim = cs.Simulation(scenario, law=law)
    taken = 0
    while sim.step():
        taken += 1
    assert taken == scenario.steps and sim.finished
    mine = tmp_path / "python"
    sim.write(mine)
    assert (mine / "timeseries.csv").read_bytes() == (out / "timeseries.csv").read_bytes()
    assert (mine / "poses.csv").read_bytes() == (out / f"poses_{law}.csv").read_bytes()
    assert (mine / "metrics.json").read_bytes() == (out / "metrics.json").read_bytes()
    assert sim.metrics() == json.loads((out / "metrics.json").read_text())


def test_compare_returns_what_swarm_compare_writes(tmp_path):
    path = cut("paper.toml", tmp_path, 3.0)
    out = tmp_path / "cli"
    swarm("compare", "--scenario", str(path), "--laws", "lloyd,min_energy", "--no-plots", "--out", str(out))
    metrics = cs.compare(cs.Scenario.load(path), laws=["lloyd", "min_energy"])
    assert metrics == json.loads((out / "metrics.json").read_text())
    with pytest.raises(ValueError, match="unknown law `nope`"):
        cs.compare(cs.Scenario.load(path), laws=["nope"])


def test_snapshot_equals_swarm_snapshot(tmp_path):
    positions = [[-1.0, -0.5], [0.2, 0.1], [1.1, 0.6], [0.5, -0.7], [-0.6, 0.6], [1.3, -0.2]]
    f = tmp_path / "positions.json"
    f.write_text(json.dumps({"positions": positions}))
    cli = swarm(
        "snapshot", "--scenario", str(ROOT / "configs/paper.toml"), "--positions", str(f), "--time", "7.5"
    )
    s = cs.Scenario.paper()
    assert cs.snapshot(s, positions, t=7.5, raw=True) + "\n" == cli.stdout
    snap = cs.snapshot(s, np.array(positions), t=7.5)
    r = snap["robots"][1]
    assert r["cell"].shape[1] == 2 and r["dG_dx_self"].shape == (2, 2)
    assert r["neighbors"] == json.loads(cli.stdout)["robots"][1]["neighbors"]
    with pytest.raises(ValueError, match=r"positions\[1\].*outside the arena"):
        cs.snapshot(s, [[0.0, 0.0], [9.0, 9.0]])
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        cs.snapshot(s, [1.0, 2.0])


def test_a_python_lloyd_gives_the_built_in_lloyds_poses(tmp_path):
    scenario = cs.Scenario.load(cut("paper.toml", tmp_path, 20.0, "lloyd"))
    built_in = cs.Simulation(scenario, law="lloyd")
    mine = cs.Simulation(scenario, law=lloyd)
    assert mine.name == "python"
    while built_in.step():
        assert mine.step()
        np.testing.assert_allclose(mine.poses, built_in.poses, rtol=0, atol=1e-9)
    assert not mine.step()
    assert mine.cost() == pytest.approx(built_in.cost(), abs=1e-12)


def test_the_state_between_steps():
    sim = cs.Simulation(cs.Scenario.paper(), law="min_energy")
    assert sim.tick == 0 and sim.t == 0.0
    assert sim.poses.shape == (6, 3) and sim.positions.shape == (6, 2)
    np.testing.assert_array_equal(sim.poses, cs.Scenario.paper().initial_poses)
    cells, nb, g = sim.cells(), sim.neighbours(), sim.integrals()
    assert len(cells) == 6 and all(c.shape[1] == 2 for c in cells)
    assert all(i not in nb[i] for i in range(6)) and all(nb)
    assert g["centroid"].shape == (6, 2) and g["dG_dx_self"].shape == (6, 2, 2)
    assert sim.cost() == pytest.approx(g["J"].sum(), rel=1e-12)
    j0 = sim.cost()
    assert sim.run(10) == 10 and sim.tick == 10
    assert sim.t == pytest.approx(10 * 0.033)
    assert sim.cost() < j0
    assert sim.commands().shape == (6, 2)
    series = sim.timeseries()
    assert list(series["k"]) == list(range(11))
    sim.reset()
    assert sim.tick == 0 and sim.cost() == j0


def test_velocities_from_the_caller_move_the_robots_under_the_worlds_limits():
    s = cs.Scenario.paper().with_set({"dynamics.model": "single_integrator", "dynamics.max_speed": 0.1})
    sim = cs.Simulation(s, law="lloyd")
    before = sim.positions
    v = np.zeros((6, 2))
    v[0] = [0.05, 0.0]  # within the cap
    v[1] = [0.0, 5.0]  # far above it: the world caps it at 0.1 m/s
    sim.step(velocities=v)
    moved = sim.positions - before
    np.testing.assert_allclose(moved[0], [0.05 * s.dt, 0.0], atol=1e-12)
    assert np.hypot(*moved[1]) == pytest.approx(0.1 * s.dt, rel=1e-9)
    np.testing.assert_allclose(moved[2:], 0.0, atol=1e-15)
    # A unicycle takes (v, ω).
    sim = cs.Simulation(cs.Scenario.paper(), law="lloyd")
    p0 = sim.poses
    sim.step(velocities=np.tile([0.1, 0.0], (6, 1)))
    np.testing.assert_allclose(sim.poses[:, 1] - p0[:, 1], 0.1 * 0.033, atol=1e-12)


def test_bad_velocities_and_laws_raise_by_name():
    sim = cs.Simulation(cs.Scenario.paper(), law="lloyd")
    with pytest.raises(ValueError, match=r"velocities: expected an array of shape \(6, 2\), got \(5, 2\)"):
        sim.step(velocities=np.zeros((5, 2)))
    v = np.zeros((6, 2))
    v[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"velocities\[4\] = \[0.0, nan\]: expected finite numbers"):
        sim.step(velocities=v)
    assert sim.tick == 0
    with pytest.raises(ValueError, match="unknown law `nope`"):
        cs.Simulation(cs.Scenario.paper(), law="nope")
    with pytest.raises(ValueError, match="law: expected"):
        cs.Simulation(cs.Scenario.paper(), law=3)


def test_a_law_that_raises_is_reported_and_its_robot_does_not_move():
    def law(view):
        if view.id == 2:
            raise KeyError("no such thing")
        return lloyd(view)

    sim = cs.Simulation(cs.Scenario.paper(), law=law)
    p0 = sim.poses
    with pytest.raises(cs.LawError, match=r"robot 2 at t = 0 s: the law raised KeyError") as e:
        sim.step()
    assert isinstance(e.value.__cause__, KeyError)
    assert sim.tick == 1
    np.testing.assert_array_equal(sim.poses[2], p0[2])
    assert not np.allclose(sim.poses[0], p0[0])
    with pytest.raises(cs.LawError, match="expected finite numbers"):
        cs.Simulation(cs.Scenario.paper(), law=lambda v: [np.nan, 0.0]).step()
    with pytest.raises(cs.LawError, match="returned 3 numbers"):
        cs.Simulation(cs.Scenario.paper(), law=lambda v: [0.0, 0.0, 0.0]).step()


def test_the_local_view_is_the_robots_own():
    seen = []

    def law(view):
        seen.append(view)
        return [0.0, 0.0]

    sim = cs.Simulation(cs.Scenario.paper(), law=law)
    # What the outside view holds at the tick, before the robots compute.
    g, nb, points = sim.integrals(), sim.neighbours(), sim.positions
    sim.step()
    assert sorted(v.id for v in seen) == list(range(6))
    for v in seen:
        i = v.id
        np.testing.assert_array_equal(v.position, points[i])
        np.testing.assert_array_equal(v.centroid, g["centroid"][i])
        assert v.mass == g["mass"][i] and v.J_i == g["J"][i]
        assert v.neighbors == nb[i]
        np.testing.assert_array_equal(v.neighbor_positions, points[v.neighbors])
        assert set(v.dG_dx_neighbors) == set(v.neighbors)
        assert v.cell.shape[1] == 2 and v.t == 0.0


def test_the_benchmark_script_runs(tmp_path):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench-python"), "--robots", "6",
         "--seconds", "0.1", "--rounds", "1", "--env", "6", "--env-steps", "2"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]
    assert rows[0]["ratio"] > 0 and len(rows) == 3
