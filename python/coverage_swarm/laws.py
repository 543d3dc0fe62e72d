"""Laws written in Python, a few lines each: what a researcher starts from.

Each is a callable ``law(view) -> [ux, uy]`` for :class:`Simulation` and for
``python -m coverage_swarm.robot --law coverage_swarm.laws:lloyd``.
"""

from __future__ import annotations

import numpy as np

from ._core import LocalView

#: The paper's gain κ (``law.kappa`` of ``configs/paper.toml``).
KAPPA = 1.0


def lloyd(view: LocalView, kappa: float = KAPPA) -> np.ndarray:
    """Lloyd's law: move towards the cell's centroid, ``u = κ (G_i - x_i)``."""
    return kappa * (view.centroid - view.position)


def quasi_static(view: LocalView, kappa: float = KAPPA) -> np.ndarray:
    """Eq. (6) of the paper: ``u = Ġ_i - (κ + Ṁ_i / M_i)(x_i - G_i)``, with
    ``Ġ_i`` taken as ``∂G_i/∂t`` (the robot's own motion left out)."""
    e = view.position - view.centroid
    return view.dG_dt - (kappa + view.mass_rate / view.mass) * e
