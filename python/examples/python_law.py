"""A law written in Python against the built-in minimum-energy law: Lloyd's
law in three lines, its cost and its effort beside min_energy's.

    python examples/python_law.py [--duration S] [--out FIGURE.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import coverage_swarm as cs  # noqa: E402


def my_lloyd(view: cs.LocalView) -> np.ndarray:
    """Move towards the centroid of the robot's own cell."""
    return 1.0 * (view.centroid - view.position)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=30.0)
    p.add_argument("--out", default="python_law.png")
    a = p.parse_args()
    scenario = cs.Scenario.paper().with_set({"time.duration": a.duration})
    fig, (cost, paths) = plt.subplots(1, 2, figsize=(11, 4))
    for law, name in [(my_lloyd, "python lloyd"), ("min_energy", "min_energy")]:
        sim = cs.Simulation(scenario, law=law)
        trail = [sim.positions]
        while sim.step():
            trail.append(sim.positions)
        s = sim.timeseries()
        cost.plot(s["t"], s["J"], label=f"{name}: effort {s['cumulative_effort_applied'][-1]:.3f}")
        trail = np.array(trail)
        for i in range(trail.shape[1]):
            paths.plot(trail[:, i, 0], trail[:, i, 1], ls="-" if law == "min_energy" else "--", lw=1)
    x0, x1, y0, y1 = scenario.arena
    paths.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", title="paths (dashed: Python)")
    cost.set(xlabel="t (s)", ylabel="J", yscale="log", title="the cost")
    cost.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
