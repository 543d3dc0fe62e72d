"""The in-process run, stepped from Python, and the one-shot calls."""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _core
from .scenario import Scenario

Law = Union[str, Callable[[_core.LocalView], Sequence[float]], None]

_TIMESERIES = (
    "k",
    "t",
    "J",
    "H",
    "cumulative_J",
    "cumulative_effort",
    "cumulative_effort_applied",
)


def _scenario(s: Any) -> _core.Scenario:
    if isinstance(s, Scenario):
        return s._inner
    raise TypeError(f"scenario: expected a coverage_swarm.Scenario, got {type(s).__name__}")


def _points(value: Any, name: str, n: Optional[int] = None) -> np.ndarray:
    """``value`` as a float64 array of shape ``(n, 2)``, or a ``ValueError`` naming it."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an array of numbers: {e}") from None
    want = f"({n}, 2)" if n is not None else "(n, 2)"
    if a.ndim != 2 or a.shape[1] != 2 or (n is not None and a.shape[0] != n):
        raise ValueError(f"{name}: expected an array of shape {want}, got {a.shape}")
    return a


class Simulation:
    """The closed loop in this process, as ``swarm compare`` runs it: the
    world's core and one robot core per robot on an in-memory bus, in
    lockstep.

    ``law`` is a law's name (``coverage_swarm.law_names()``), ``None`` for the
    scenario's own, or a callable ``law(view) -> [ux, uy]`` that receives one
    robot's :class:`LocalView` (only what that robot's core knows) and
    returns the velocity of its controlled point. ``step(velocities=...)``
    instead takes every robot's command from the caller.

    A run stepped to its end writes (:meth:`write`) the same
    ``timeseries.csv`` and ``poses.csv`` as ``swarm compare --poses``.
    """

    def __init__(self, scenario: Scenario, law: Law = None, name: Optional[str] = None) -> None:
        if law is not None and not callable(law) and not isinstance(law, str):
            raise ValueError("law: expected a law's name, a callable or None")
        self.scenario = scenario
        self._core = _core.Simulation(_scenario(scenario), law, name)

    # Stepping -----------------------------------------------------------

    def step(self, velocities: Any = None) -> bool:
        """One tick. With ``velocities`` (shape ``(n, 2)``: ``(v, ω)`` per
        robot for a unicycle, ``(vx, vy)`` for a single integrator), those are
        the robots' commands instead of the law's; the world applies its
        limits and dynamics either way. Returns ``False`` once the run is
        over. Raises :class:`LawError` after the tick if a Python law raised
        (that robot commanded no motion)."""
        if velocities is None:
            return self._core.step()
        v = _points(velocities, "velocities", len(self._core.ids()))
        bad = ~np.isfinite(v).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(
                f"velocities[{i}] = [{v[i, 0]}, {v[i, 1]}]: expected finite numbers"
            )
        return self._core.step(v.ravel().tolist())

    def run(self, steps: Optional[int] = None) -> int:
        """Up to ``steps`` ticks (to the end with ``None``); returns how many."""
        if steps is not None and (not isinstance(steps, (int, np.integer)) or steps < 0):
            raise ValueError(f"steps: expected a whole number >= 0, got {steps!r}")
        return self._core.run(None if steps is None else int(steps))

    def reset(self) -> None:
        """Back to t = 0, with the same law."""
        self._core.reset()

    # State --------------------------------------------------------------

    @property
    def t(self) -> float:
        """The time of the current tick (s)."""
        return self._core.t

    @property
    def tick(self) -> int:
        """The current tick ``k``."""
        return self._core.tick

    @property
    def steps(self) -> int:
        """The run's last tick ``K``."""
        return self._core.steps

    @property
    def finished(self) -> bool:
        return self._core.finished

    @property
    def law(self) -> str:
        """The law's name (``lloyd``'s protocol for a Python law)."""
        return self._core.law

    @property
    def name(self) -> str:
        """The run's name in its files."""
        return self._core.name

    @property
    def ids(self) -> List[int]:
        """The robots of the tick, ascending ids (the rows of every array)."""
        return self._core.ids()

    @property
    def poses(self) -> np.ndarray:
        """Shape ``(n, 3)``: ``x, y, θ`` (the axle centre for a unicycle)."""
        return np.asarray(self._core.poses_flat(), dtype=np.float64).reshape(-1, 3)

    @property
    def positions(self) -> np.ndarray:
        """Shape ``(n, 2)``: the controlled points the cells are made of."""
        return np.asarray(self._core.positions_flat(), dtype=np.float64).reshape(-1, 2)

    def cells(self) -> List[np.ndarray]:
        """Each robot's Voronoi cell: its vertices, counter-clockwise, ``(m, 2)``."""
        return [np.asarray(c, dtype=np.float64).reshape(-1, 2) for c in self._core.cells_flat()]

    def neighbours(self) -> List[List[int]]:
        """Each robot's Delaunay neighbours (ids)."""
        return self._core.neighbours()

    neighbors = neighbours

    def integrals(self) -> Dict[str, np.ndarray]:
        """Each cell's integrals: ``mass``, ``mass_rate``, ``J``, ``H`` (n),
        ``centroid``, ``dG_dt`` (n, 2) and ``dG_dx_self`` (n, 2, 2)."""
        raw = self._core.integrals_flat()
        shapes = {"centroid": (-1, 2), "dG_dt": (-1, 2), "dG_dx_self": (-1, 2, 2)}
        return {
            k: np.asarray(v, dtype=np.float64).reshape(shapes.get(k, (-1,)))
            for k, v in raw.items()
        }

    def cost(self) -> float:
        """The coverage cost ``J`` at the current tick."""
        return self._core.cost()

    def commands(self) -> np.ndarray:
        """The commands of the last step, shape ``(n, 2)`` in the order of the
        robots then: ``(v, ω)`` or ``(vx, vy)`` as asked, before the world's
        limits (NaN where a robot sent none)."""
        rows = self._core.commands()
        return np.asarray([[a, b] for _, a, b in rows], dtype=np.float64).reshape(-1, 2)

    def metrics(self) -> dict:
        """The run's ``metrics.json`` so far: ``{"scenario", "laws": {name: {...}}, ...}``."""
        return json.loads(self._core.metrics_json())

    def timeseries(self) -> Dict[str, np.ndarray]:
        """The columns of ``timeseries.csv`` so far."""
        rows = np.asarray(self._core.timeseries(), dtype=np.float64).reshape(-1, len(_TIMESERIES))
        out = {name: rows[:, i] for i, name in enumerate(_TIMESERIES)}
        out["k"] = out["k"].astype(np.int64)
        return out

    def write(self, directory: Union[str, os.PathLike], plots: bool = False) -> None:
        """Writes ``metrics.json``, ``timeseries.csv``, ``poses.csv`` and
        ``scenario.toml`` (and the figures with ``plots``) into ``directory``."""
        self._core.write(os.fspath(directory), bool(plots))

    def __repr__(self) -> str:
        return repr(self._core)


def _arrays(value: Any) -> Any:
    """Lists of numbers as numpy arrays, recursively (a snapshot's fields)."""
    if isinstance(value, dict):
        return {k: _arrays(v) for k, v in value.items()}
    if isinstance(value, list):
        if value and all(isinstance(v, dict) for v in value):
            return [_arrays(v) for v in value]
        try:
            return np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            return [_arrays(v) for v in value]
    return value


def snapshot(scenario: Scenario, positions: Any, t: float = 0.0, raw: bool = False) -> Any:
    """What ``swarm snapshot`` prints for ``positions`` (shape ``(n, 2)``,
    robot id = index) at time ``t``: every robot's cell, integrals and every
    law's command. Lists of numbers come back as numpy arrays, but for
    ``neighbors`` (ids); ``raw=True`` gives the JSON text itself."""
    p = _points(positions, "positions")
    text = _core.snapshot_json(_scenario(scenario), p.ravel().tolist(), float(t))
    if raw:
        return text
    out = json.loads(text)
    for r in out["robots"]:
        ids = r.pop("neighbors")
        r.update(_arrays(r))
        r["neighbors"] = ids
        r["dG_dx_neighbors"] = {
            int(j): np.asarray(m, dtype=np.float64) for j, m in r["dG_dx_neighbors"].items()
        }
    return out


def compare(
    scenario: Scenario,
    laws: Optional[Sequence[str]] = None,
    out: Union[str, os.PathLike, None] = None,
    poses: bool = False,
    plots: bool = False,
) -> dict:
    """Runs ``laws`` (every law that can run this many robots with ``None``)
    in this process, as ``swarm compare`` does, and returns its
    ``metrics.json``; with ``out``, also writes its files there."""
    if isinstance(laws, str):
        laws = [s.strip() for s in laws.split(",") if s.strip()]
    text = _core.compare_json(
        _scenario(scenario),
        None if laws is None else list(laws),
        None if out is None else os.fspath(out),
        bool(poses),
        bool(plots),
    )
    return json.loads(text)
