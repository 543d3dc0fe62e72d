"""Scenarios: the TOML schema of ``configs/``, checked as the command line checks it."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Iterable, Mapping, Union

import numpy as np

from . import _core

SetValue = Union[str, int, float, bool, None, list, tuple]


def _toml_value(value: Any, key: str) -> str:
    """``value`` as a TOML literal, for ``key=value`` overrides."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, key) for v in value) + "]"
    raise ValueError(f"--set {key}: cannot write a {type(value).__name__} as a TOML value")


class Scenario:
    """A validated scenario: arena, time, robots, dynamics, density and law.

    Build one with :meth:`load`, :meth:`from_toml` or :meth:`paper`; change
    it with :meth:`with_set`, which takes the keys and applies the checks of
    the command line's ``--set``. Bad input raises ``ValueError`` with the
    command line's message, naming the field and what was expected.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _core.Scenario) -> None:
        if not isinstance(inner, _core.Scenario):
            raise TypeError("use Scenario.load, Scenario.from_toml or Scenario.paper")
        self._inner = inner

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Scenario":
        """Reads and checks the scenario file at ``path``."""
        return cls(_core.Scenario.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, origin: str = "<string>") -> "Scenario":
        """Parses and checks a scenario from TOML text; ``origin`` prefixes errors."""
        return cls(_core.Scenario.from_toml(text, origin))

    @classmethod
    def paper(cls) -> "Scenario":
        """The paper's scenario: six GRITSBots, two moving bumps, 60 s at dt = 0.033 s."""
        return cls(_core.Scenario.paper())

    def with_set(
        self, overrides: Union[Mapping[str, SetValue], Iterable[str]]
    ) -> "Scenario":
        """This scenario with overrides, ``{"law.kind": "lloyd", "time.duration": 5}``
        or ``["law.kind=lloyd", ...]``: the keys and checks of ``--set``
        (``None`` removes an optional field)."""
        if isinstance(overrides, Mapping):
            sets = [f"{k}={_toml_value(v, k)}" for k, v in overrides.items()]
        elif isinstance(overrides, str):
            sets = [overrides]
        else:
            sets = [str(s) for s in overrides]
        return Scenario(self._inner.with_sets(sets))

    def to_toml(self) -> str:
        """The scenario as TOML (what ``swarm compare`` writes as ``scenario.toml``)."""
        return self._inner.to_toml()

    def to_dict(self) -> dict:
        """Every field, defaults filled in, as plain Python values."""
        return json.loads(self._inner.to_json())

    def density(self, points: Any, t: float = 0.0) -> np.ndarray:
        """The density ``phi(q, t)`` at ``points`` (shape ``(m, 2)``), shape ``(m,)``."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ValueError(f"points: expected an array of shape (m, 2), got {p.shape}")
        return np.asarray(self._inner.density_flat(p.ravel().tolist(), float(t)))

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def robot_count(self) -> int:
        return self._inner.robot_count

    @property
    def dt(self) -> float:
        return self._inner.dt

    @property
    def steps(self) -> int:
        """The run's last tick ``K`` (ticks ``0..=K``)."""
        return self._inner.steps

    @property
    def law(self) -> str:
        return self._inner.law

    @property
    def model(self) -> str:
        """``"unicycle"`` or ``"single_integrator"``."""
        return self._inner.model

    @property
    def arena(self) -> tuple:
        """``(x_min, x_max, y_min, y_max)``."""
        return self._inner.arena

    @property
    def initial_poses(self) -> np.ndarray:
        """The initial poses, shape ``(n, 3)``: ``x, y, θ``."""
        return np.asarray(self._inner.initial_poses_flat(), dtype=np.float64).reshape(-1, 3)

    def limits(self) -> np.ndarray:
        """The largest command the world applies as asked, per component:
        ``[v, ω]`` for a unicycle (from the wheels' limit), ``[s, s]`` for a
        single integrator with a speed cap ``s`` (``inf`` without one)."""
        d = self.to_dict()["dynamics"]
        if d["model"] == "unicycle":
            wheel = d["wheel_radius"] * d["max_wheel_speed"]
            w = 2.0 * wheel / d["axle_length"]
            v = wheel if d.get("max_speed") is None else min(wheel, d["max_speed"])
            if d.get("max_turn_rate") is not None:
                w = min(w, d["max_turn_rate"])
            return np.array([v, w])
        s = d.get("max_speed")
        s = math.inf if s is None else s
        return np.array([s, s])

    def __repr__(self) -> str:
        return repr(self._inner)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self.to_toml() == other.to_toml()

    def __hash__(self) -> int:
        return hash(self.to_toml())
