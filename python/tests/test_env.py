"""The multi-agent environment: PettingZoo's API test, seeds, observations and rewards."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

import coverage_swarm as cs  # noqa: E402
from coverage_swarm.env import CoverageEnv, CoverageParallelEnv  # noqa: E402


def short(seconds=1.0):
    return cs.Scenario.paper().with_set({"time.duration": seconds})


def test_the_parallel_api():
    parallel_api_test(CoverageParallelEnv(short(), patch=4, random_starts=True), num_cycles=40)


def episode(env, seed):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs]
    while env.agents:
        actions = {a: env.action_space(a).low + rng.random(2) * 2 * env.action_space(a).high
                   for a in env.agents}
        obs, rewards, _, _, _ = env.step(actions)
        trace.append((obs, rewards))
    return trace


def same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return np.array_equal(a, b)


def test_two_seeded_episodes_are_identical_and_another_seed_differs():
    env = CoverageParallelEnv(short(), random_starts=True, patch=3)
    first, second = episode(env, 7), episode(env, 7)
    assert same(first, second)
    assert not same(first[0], episode(env, 8)[0])


def test_observations_are_the_robots_own_and_rewards_the_cost_decrease():
    env = CoverageParallelEnv(short(2.0), k=3, patch=5)
    obs, _ = env.reset()
    sim = env.simulation
    o = obs["robot_2"]
    assert o["neighbours"].shape == (3, 2) and o["patch"].shape == (5, 5)
    assert o["neighbour_mask"].sum() == min(3, len(sim.neighbours()[2]))
    g = sim.integrals()
    assert o["cell"][0] == pytest.approx(g["mass"][2], rel=1e-6)
    j0 = sim.cost()
    towards = {}
    for a in env.agents:
        towards[a] = np.array([0.1, 0.0], dtype=np.float32)
    _, rewards, _, truncations, infos = env.step(towards)
    assert rewards["robot_0"] == pytest.approx(j0 - sim.cost())
    assert len(set(rewards.values())) == 1 and not any(truncations.values())
    with pytest.raises(ValueError, match="no action for robot_1"):
        env.step({"robot_0": [0.0, 0.0]})


def test_the_episode_ends_at_the_scenarios_duration():
    env = CoverageParallelEnv(short(0.33))
    env.reset()
    steps = 0
    while env.agents:
        _, _, _, trunc, _ = env.step({a: [0.0, 0.0] for a in env.agents})
        steps += 1
    assert steps == env.scenario.steps and all(trunc.values())


def test_the_centralized_gymnasium_wrapper():
    env = CoverageEnv(short(0.33), reward="local")
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs) and isinstance(r, float)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="reward: expected one of"):
        CoverageParallelEnv(short(), reward="nope")
    with pytest.raises(ValueError, match="k: expected"):
        CoverageParallelEnv(short(), k=-1)
