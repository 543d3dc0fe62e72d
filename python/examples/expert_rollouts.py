"""Expert rollouts for imitation learning: the minimum-energy law drives the
swarm from random starts; each robot's observation (what the environment
gives it) and the command its law asked for are saved as arrays.

    python examples/expert_rollouts.py [--episodes N] [--out rollouts.npz]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import coverage_swarm as cs  # noqa: E402
from coverage_swarm.env import observe  # noqa: E402


def rollout(scenario: cs.Scenario, law: str, k: int):
    sim = cs.Simulation(scenario, law=law)
    obs, actions = [], []
    while True:
        o = observe(sim, k=k)
        if not sim.step():
            break
        obs.append(o)
        actions.append(sim.commands())
    stack = {key: np.array([[r[key] for r in tick] for tick in obs]) for key in obs[0][0]}
    return stack, np.array(actions)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=4)
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--law", default="min_energy")
    p.add_argument("--out", default="rollouts.npz")
    a = p.parse_args()
    base = cs.Scenario.paper().with_set({"time.duration": a.duration})
    rng = np.random.default_rng(0)
    x0, x1, y0, y1 = base.arena
    data = {}
    for e in range(a.episodes):
        n = base.robot_count
        starts = np.column_stack([rng.uniform(x0 + 0.1, x1 - 0.1, n),
                                  rng.uniform(y0 + 0.1, y1 - 0.1, n),
                                  rng.uniform(-np.pi, np.pi, n)])
        obs, act = rollout(base.with_set({"robots.initial": starts.tolist()}), a.law, k=6)
        for key, v in obs.items():
            data.setdefault(key, []).append(v)
        data.setdefault("action", []).append(act)
    arrays = {key: np.concatenate(v) for key, v in data.items()}
    np.savez(a.out, **arrays)
    print({key: v.shape for key, v in arrays.items()})
    act = arrays["action"].reshape(-1, 2)
    plt.hist2d(act[:, 0], act[:, 1], bins=40)
    plt.xlabel("v (m/s)")
    plt.ylabel("ω (rad/s)")
    plt.title(f"{a.law}'s commands over {a.episodes} episodes")
    plt.savefig(a.out.replace(".npz", ".png"), dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
