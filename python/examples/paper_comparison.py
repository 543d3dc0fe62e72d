"""The paper's comparison from Python: every law on the paper's scenario,
J(t) of each, and ∫J against the effort applied (the paper's Figs. 1, 2, 4).

    python examples/paper_comparison.py [--duration S] [--out FIGURE.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import coverage_swarm as cs  # noqa: E402

LAWS = ["lloyd", "quasi_static", "lee_neumann", "min_energy", "min_energy_swarm"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=60.0)
    p.add_argument("--out", default="paper_comparison.png")
    a = p.parse_args()
    scenario = cs.Scenario.paper().with_set({"time.duration": a.duration})
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for law in LAWS:
        sim = cs.Simulation(scenario, law=law)
        sim.run()
        series = sim.timeseries()
        left.semilogy(series["t"], series["J"], label=law)
        m = sim.metrics()["laws"][law]
        right.scatter(m["integral_effort_applied"], m["integral_J"], label=law)
        print(f"{law:>18}: ∫J = {m['integral_J']:.4f}, effort applied = {m['integral_effort_applied']:.4f}")
    left.set(xlabel="t (s)", ylabel="J", title=f"{scenario.name}: the cost")
    right.set(xlabel="∫‖u‖² applied", ylabel="∫J dt", title="cost against effort")
    left.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
