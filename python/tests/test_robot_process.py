"""A law written in Python as a real robot process over Zenoh, beside robot-node processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np

import coverage_swarm as cs

from conftest import binary, cut, free_port

LIMIT_S = 240


def read_poses(path):
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    return rows[np.lexsort((rows[:, 1], rows[:, 0]))]


def test_three_python_robots_and_three_robot_nodes_give_the_in_process_poses(tmp_path):
    scenario = cut("paper.toml", tmp_path, 4.0, "lloyd")
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    prefix = f"coverage/pytest-{os.getpid()}-{port}"
    out = tmp_path / "out"
    zenoh = ["--no-multicast-scouting", "--prefix", prefix]
    procs = []
    logs = []

    def start(args, name):
        log = open(tmp_path / f"{name}.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=log))

    try:
        start(
            [str(binary("sim-world")), "--scenario", str(scenario), "--out", str(out),
             "--listen", endpoint, "--poses", "--clock", "lockstep", *zenoh],
            "world",
        )
        for i in range(6):
            common = ["--id", str(i), "--scenario", str(scenario), "--connect", endpoint, *zenoh]
            if i % 2:
                start([sys.executable, "-m", "coverage_swarm.robot",
                       "--law", "coverage_swarm.laws:lloyd", *common], f"python-{i}")
            else:
                start([str(binary("robot-node")), *common], f"robot-{i}")
        procs[0].wait(timeout=LIMIT_S)
        assert procs[0].returncode == 0, (tmp_path / "world.log").read_text()
        for p in procs[1:]:
            p.wait(timeout=30)
        for i in (1, 3, 5):
            assert procs[1 + i].returncode == 0, (tmp_path / f"python-{i}.log").read_text()
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        end = time.time() + 5
        for p in procs:
            while p.poll() is None and time.time() < end:
                time.sleep(0.05)
            if p.poll() is None:
                p.kill()
                p.wait()
        for log in logs:
            log.close()

    sim = cs.Simulation(cs.Scenario.load(scenario), law="lloyd")
    sim.run()
    sim.write(tmp_path / "in-process")
    got = read_poses(out / "poses.csv")
    want = read_poses(tmp_path / "in-process" / "poses.csv")
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_the_robot_refuses_a_missing_or_wrong_law(tmp_path):
    r = subprocess.run([sys.executable, "-m", "coverage_swarm.robot", "--id", "0"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--law: expected MODULE:FUNCTION" in r.stderr
    r = subprocess.run([sys.executable, "-m", "coverage_swarm.robot", "--law", "no_such_module:f"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "cannot import no_such_module" in r.stderr
    r = subprocess.run([sys.executable, "-m", "coverage_swarm.robot",
                        "--law", "coverage_swarm.laws:lloyd", "--id", "0", "--scenario", "/no/such.toml"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "/no/such.toml" in r.stderr
