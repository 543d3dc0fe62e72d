"""A scripted and a random policy in the multi-agent environment: the
scripted one drives each unicycle towards its cell's centroid from its own
observation; the random one samples the action space. Plots the cost.

    python examples/env_policy.py [--duration S] [--out FIGURE.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import coverage_swarm as cs  # noqa: E402
from coverage_swarm.env import CoverageParallelEnv  # noqa: E402


def towards_centroid(obs: dict, limits: np.ndarray) -> np.ndarray:
    """(v, ω) that turns the robot towards its centroid and drives on."""
    _, _, theta = obs["pose"]
    to = obs["cell"][1:3]
    heading = np.arctan2(to[1], to[0]) - theta
    heading = (heading + np.pi) % (2 * np.pi) - np.pi
    v = min(limits[0], 2.0 * np.hypot(*to)) * max(np.cos(heading), 0.0)
    return np.array([v, np.clip(3.0 * heading, -limits[1], limits[1])])


def episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    costs = [env.simulation.cost()]
    while env.agents:
        obs, _, _, _, infos = env.step({a: policy(a, obs[a]) for a in env.agents})
        costs.append(next(iter(infos.values()))["J"])
    return np.array(costs)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--out", default="env_policy.png")
    a = p.parse_args()
    env = CoverageParallelEnv(cs.Scenario.paper().with_set({"time.duration": a.duration}),
                              random_starts=True)
    limits = env.action_space("robot_0").high
    scripted = episode(env, lambda agent, o: towards_centroid(o, limits), seed=3)
    random = episode(env, lambda agent, o: env.action_space(agent).sample(), seed=3)
    t = np.arange(len(scripted)) * env.scenario.dt
    plt.semilogy(t, scripted, label="towards the centroid (scripted)")
    plt.semilogy(t, random, label="random")
    plt.xlabel("t (s)")
    plt.ylabel("J")
    plt.legend()
    plt.savefig(a.out, dpi=120)
    print(f"scripted: J {scripted[0]:.3f} -> {scripted[-1]:.3f}; random: -> {random[-1]:.3f}")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
