"""coverage_swarm: decentralized, time-varying coverage control from Python.

The same Rust cores as the ``swarm`` command line and the ``robot-node``
processes: Santos, Mayya, Notomista and Egerstedt's minimum-energy law and
the classic laws, exact integrals of a time-varying density over each
robot's Voronoi cell, and a law written in Python that runs in process or
as one real robot process over Zenoh.

>>> import coverage_swarm as cs
>>> sim = cs.Simulation(cs.Scenario.paper(), law="min_energy")
>>> sim.run(30)
30
>>> sim.poses.shape
(6, 3)
"""

from __future__ import annotations

from ._core import LawError, LocalView, law_names
from .scenario import Scenario
from .simulation import Simulation, compare, snapshot

__all__ = [
    "LawError",
    "LocalView",
    "Scenario",
    "Simulation",
    "compare",
    "law_names",
    "snapshot",
]

__version__ = "0.1.0"
