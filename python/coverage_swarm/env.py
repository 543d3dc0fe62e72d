"""A multi-agent environment for learning: PettingZoo's ``ParallelEnv``.

Each agent ``robot_i`` observes only what its robot knows:

* ``pose``: its ``x, y, θ`` (3);
* ``cell``: its cell's integrals relative to it, ``[M_i, G_x - x, G_y - y,
  ∂G_x/∂t, ∂G_y/∂t, J_i]`` (6), ``x`` its controlled point;
* ``neighbours``: the relative positions of up to ``k`` Delaunay
  neighbours, nearest first, zero-padded (k, 2), with ``neighbour_mask``
  (k) 1 where a neighbour is;
* ``patch`` (with ``patch=m > 0``): the density at ``m × m`` points around
  it, a square of side ``patch_size`` centred on it (0 outside the arena),
  like CoverageControl's local map.

It acts with a velocity bounded by the scenario's limits: ``(v, ω)`` for a
unicycle, ``(vx, vy)`` for a single integrator; the world applies its limits
and dynamics. Rewards (``reward=``):

* ``"cost_decrease"`` (default): every agent gets ``J(t_k) − J(t_{k+1})``,
  the decrease of the swarm's coverage cost over the step (a shared,
  cooperative reward whose sum over an episode is ``J(0) − J(T)``);
* ``"local"``: the decrease of its own cell's ``J_i``;
* ``"negative_cost"``: ``−J(t_{k+1}) · dt``, whose sum is ``−∫J``.

Episodes end (truncation) at the scenario's duration, or after
``max_steps``. ``reset(seed=s)`` with ``random_starts=True`` draws the
starting poses from ``s``; the same seed gives the same episode.
"""

from __future__ import annotations

import functools
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .scenario import Scenario
from .simulation import Simulation

try:
    import gymnasium
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - an optional dependency
    raise ImportError(
        "coverage_swarm.env needs pettingzoo and gymnasium: pip install 'coverage-swarm[env]'"
    ) from e

REWARDS = ("cost_decrease", "local", "negative_cost")
CELL_FEATURES = 6


def observe(
    sim: Simulation,
    k: int = 6,
    patch: int = 0,
    patch_size: float = 0.5,
    scenario: Optional[Scenario] = None,
) -> List[Dict[str, np.ndarray]]:
    """Every robot's observation at the simulation's current tick, in the
    order of ``sim.ids`` (what the environment gives each agent)."""
    poses, points = sim.poses, sim.positions
    g = sim.integrals()
    neighbours = sim.neighbours()
    scenario = scenario or sim.scenario
    out = []
    if patch > 0:
        offsets = (np.arange(patch) + 0.5) / patch * patch_size - patch_size / 2
        gx, gy = np.meshgrid(offsets, offsets)
        grid = np.stack([gx.ravel(), gy.ravel()], axis=1)
        x0, x1, y0, y1 = scenario.arena
    index = {rid: i for i, rid in enumerate(sim.ids)}
    for i in range(len(poses)):
        x = points[i]
        cell = np.array(
            [
                g["mass"][i],
                g["centroid"][i, 0] - x[0],
                g["centroid"][i, 1] - x[1],
                g["dG_dt"][i, 0],
                g["dG_dt"][i, 1],
                g["J"][i],
            ],
            dtype=np.float32,
        )
        rel = np.array(
            [points[index[j]] - x for j in neighbours[i] if j in index], dtype=np.float64
        ).reshape(-1, 2)
        rel = rel[np.argsort(np.hypot(rel[:, 0], rel[:, 1]), kind="stable")][:k]
        nb = np.zeros((k, 2), dtype=np.float32)
        mask = np.zeros(k, dtype=np.float32)
        nb[: len(rel)] = rel
        mask[: len(rel)] = 1.0
        o = {
            "pose": poses[i].astype(np.float32),
            "cell": cell,
            "neighbours": nb,
            "neighbour_mask": mask,
        }
        if patch > 0:
            q = grid + x
            inside = (q[:, 0] >= x0) & (q[:, 0] <= x1) & (q[:, 1] >= y0) & (q[:, 1] <= y1)
            phi = np.zeros(len(q))
            if inside.any():
                phi[inside] = scenario.density(q[inside], sim.t)
            o["patch"] = phi.reshape(patch, patch).astype(np.float32)
        out.append(o)
    return out


class CoverageParallelEnv(ParallelEnv):
    """The coverage swarm as a PettingZoo ``ParallelEnv`` (agents ``robot_0`` …).

    Parameters: ``scenario`` (the paper's by default); ``k`` neighbours
    observed; ``patch`` (m, 0 for none) and ``patch_size`` (side of the
    patch, metres; a quarter of the arena's width by default); ``reward``
    (see the module); ``random_starts`` (draw each episode's starting poses
    from the seed); ``max_steps`` (shorter episodes).
    """

    metadata = {"name": "coverage_swarm_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(
        self,
        scenario: Optional[Scenario] = None,
        k: int = 6,
        patch: int = 0,
        patch_size: Optional[float] = None,
        reward: str = "cost_decrease",
        random_starts: bool = False,
        max_steps: Optional[int] = None,
    ) -> None:
        if reward not in REWARDS:
            raise ValueError(f"reward: expected one of {', '.join(REWARDS)}, got {reward!r}")
        if not isinstance(k, int) or k < 0:
            raise ValueError(f"k: expected a whole number >= 0, got {k!r}")
        if not isinstance(patch, int) or patch < 0:
            raise ValueError(f"patch: expected a whole number >= 0, got {patch!r}")
        if max_steps is not None and (not isinstance(max_steps, int) or max_steps < 1):
            raise ValueError(f"max_steps: expected a whole number >= 1, got {max_steps!r}")
        self.scenario = scenario or Scenario.paper()
        x0, x1, y0, y1 = self.scenario.arena
        self.k, self.patch, self.reward = k, patch, reward
        self.patch_size = float(patch_size) if patch_size is not None else (x1 - x0) / 4
        if not self.patch_size > 0:
            raise ValueError(f"patch_size: expected a positive length, got {patch_size!r}")
        self.random_starts = random_starts
        if random_starts and self.scenario.to_dict()["arena"].get("obstacle"):
            raise ValueError("random_starts: the scenario has obstacles; give the starts in it")
        self.max_steps = min(max_steps or self.scenario.steps, self.scenario.steps)
        n = self.scenario.robot_count
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: List[str] = []
        limits = self.scenario.limits()
        if not np.isfinite(limits).all():
            # No cap: crossing the arena in a second.
            limits = np.full(2, float(np.hypot(x1 - x0, y1 - y0)))
        self._limits = limits.astype(np.float32)
        self._sim: Optional[Simulation] = None
        self._rng = np.random.default_rng()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> "spaces.Dict":
        inf = np.float32(np.inf)
        d = {
            "pose": spaces.Box(-inf, inf, (3,), np.float32),
            "cell": spaces.Box(-inf, inf, (CELL_FEATURES,), np.float32),
            "neighbours": spaces.Box(-inf, inf, (self.k, 2), np.float32),
            "neighbour_mask": spaces.Box(0.0, 1.0, (self.k,), np.float32),
        }
        if self.patch > 0:
            d["patch"] = spaces.Box(0.0, inf, (self.patch, self.patch), np.float32)
        return spaces.Dict(d)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> "spaces.Box":
        return spaces.Box(-self._limits, self._limits, (2,), np.float32)

    def _starts(self) -> Scenario:
        if not self.random_starts:
            return self.scenario
        x0, x1, y0, y1 = self.scenario.arena
        n = self.scenario.robot_count
        margin = 0.05 * min(x1 - x0, y1 - y0)
        poses = np.column_stack(
            [
                self._rng.uniform(x0 + margin, x1 - margin, n),
                self._rng.uniform(y0 + margin, y1 - margin, n),
                self._rng.uniform(-np.pi, np.pi, n),
            ]
        )
        return self.scenario.with_set({"robots.initial": poses.tolist()})

    def _observations(self) -> Dict[str, Dict[str, np.ndarray]]:
        assert self._sim is not None
        obs = observe(self._sim, self.k, self.patch, self.patch_size, self.scenario)
        return {f"robot_{i}": o for i, o in zip(self._sim.ids, obs)}

    def reset(
        self, seed: Optional[int] = None, options: Optional[dict] = None
    ) -> Tuple[Dict[str, Any], Dict[str, dict]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._sim = Simulation(self._starts(), law="lloyd", name="env")
        self.agents = list(self.possible_agents)
        obs = self._observations()
        return obs, {a: {} for a in self.agents}

    def step(self, actions: Dict[str, Any]):
        if self._sim is None or not self.agents:
            raise RuntimeError("step: call reset() first (the episode is over)")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {', '.join(missing)}")
        v = np.zeros((len(self._sim.ids), 2))
        for i, rid in enumerate(self._sim.ids):
            a = np.asarray(actions[f"robot_{rid}"], dtype=np.float64).reshape(-1)
            if a.shape != (2,):
                raise ValueError(f"actions[robot_{rid}]: expected 2 numbers, got shape {a.shape}")
            v[i] = np.clip(a, -self._limits, self._limits)
        before_j = self._sim.cost()
        before_ji = self._sim.integrals()["J"] if self.reward == "local" else None
        self._sim.step(v)
        j = self._sim.cost()
        if self.reward == "cost_decrease":
            r = np.full(len(self._sim.ids), before_j - j)
        elif before_ji is not None:
            r = before_ji - self._sim.integrals()["J"]
        else:
            r = np.full(len(self._sim.ids), -j * self.scenario.dt)
        over = self._sim.tick >= self.max_steps or self._sim.finished
        obs = self._observations()
        names = [f"robot_{i}" for i in self._sim.ids]
        rewards = {a: float(x) for a, x in zip(names, r)}
        terminations = {a: False for a in names}
        truncations = {a: over for a in names}
        infos = {a: {"t": self._sim.t, "J": j} for a in names}
        if over:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The whole swarm's poses, flat (for centralized critics)."""
        if self._sim is None:
            return np.zeros(3 * len(self.possible_agents), dtype=np.float32)
        return self._sim.poses.astype(np.float32).ravel()

    @property
    def simulation(self) -> Optional[Simulation]:
        """The episode's simulation (None before ``reset``)."""
        return self._sim

    def render(self) -> None:
        return None

    def close(self) -> None:
        self._sim = None


class CoverageEnv(gymnasium.Env):
    """One centralized agent for the whole swarm (Gymnasium): the agents'
    observations stacked, one action of shape ``(n, 2)``; the reward is the
    shared one (``cost_decrease``, ``negative_cost``) or the sum of the
    local ones (``local``)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: Optional[Scenario] = None, **kwargs: Any) -> None:
        self.parallel = CoverageParallelEnv(scenario, **kwargs)
        agents = self.parallel.possible_agents
        one = self.parallel.observation_space(agents[0])
        self.observation_space = spaces.Dict(
            {
                key: spaces.Box(
                    np.repeat(box.low[None], len(agents), axis=0),
                    np.repeat(box.high[None], len(agents), axis=0),
                    dtype=np.float32,
                )
                for key, box in one.spaces.items()
            }
        )
        lim = self.parallel.action_space(agents[0]).high
        self.action_space = spaces.Box(
            -np.repeat(lim[None], len(agents), axis=0),
            np.repeat(lim[None], len(agents), axis=0),
            dtype=np.float32,
        )

    def _stack(self, obs: Dict[str, Dict[str, np.ndarray]]) -> Dict[str, np.ndarray]:
        agents = self.parallel.possible_agents
        keys = self.parallel.observation_space(agents[0]).spaces.keys()
        return {key: np.stack([obs[a][key] for a in agents]) for key in keys}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs, _ = self.parallel.reset(seed=seed, options=options)
        return self._stack(obs), {}

    def step(self, action: Any):
        a = np.asarray(action, dtype=np.float64)
        names = self.parallel.possible_agents
        obs, rewards, _, truncations, infos = self.parallel.step(
            {n: a[i] for i, n in enumerate(names)}
        )
        r = list(rewards.values())
        # The shared rewards once; the local ones summed over the swarm.
        reward = float(sum(r)) if self.parallel.reward == "local" else float(np.mean(r))
        truncated = any(truncations.values())
        info = next(iter(infos.values()), {})
        return self._stack(obs), reward, False, truncated, info
