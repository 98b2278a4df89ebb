"""Cheap baseline agents for the benchmark: ``act(obs) -> action``.

- ``RandomAgent``: every action drawn uniformly.
- ``QLearningAgent``: tabular Q-learning over a small state read off the
  observation (the last action, whether both inner touch sensors press,
  whether an outer one does), ε-greedy; numpy only.

An agent may also have ``reset(obs)`` (called at each episode's start) and
``observe(obs, action, reward, next_obs, terminated, truncated)`` (called
after each step), which ``benchmark.run_agent`` calls when they exist.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["QLearningAgent", "RandomAgent"]

#: The touch sensors in the flat observation: left-inner, left-outer,
#: right-inner, right-outer, palm (N).
TOUCH = slice(69, 74)
INNER, OUTER = (0, 2), (1, 3)


class RandomAgent:
    """Draws every action uniformly (14 actions, reset-robot included)."""

    name = "random"

    def __init__(self, seed: int, n_actions: int = 14) -> None:
        self.n = n_actions
        self.rng = np.random.default_rng(seed)

    def act(self, obs: npt.NDArray[np.float32]) -> int:
        return int(self.rng.integers(self.n))


class QLearningAgent:
    """Tabular Q-learning; state = (last action, holding, opened against something)."""

    name = "q-learning"

    def __init__(
        self,
        seed: int,
        n_actions: int = 14,
        alpha: float = 0.5,
        gamma: float = 0.9,
        epsilon: float = 0.2,
    ) -> None:
        self.n = n_actions
        self.rng = np.random.default_rng(seed)
        self.q = np.zeros((n_actions + 1, 2, 2, n_actions))
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
        self.state: tuple[int, int, int] = (n_actions, 0, 0)

    @staticmethod
    def features(obs: npt.NDArray[np.float32]) -> tuple[int, int]:
        touch = obs[TOUCH]
        return int(all(touch[i] > 0.5 for i in INNER)), int(any(touch[i] > 0.5 for i in OUTER))

    def reset(self, obs: npt.NDArray[np.float32]) -> None:
        self.state = (self.n, *self.features(obs))

    def act(self, obs: npt.NDArray[np.float32]) -> int:
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n))
        values = self.q[self.state]
        best = np.flatnonzero(values == values.max())
        return int(self.rng.choice(best))

    def observe(
        self,
        obs: npt.NDArray[np.float32],
        action: int,
        reward: float,
        next_obs: npt.NDArray[np.float32],
        terminated: bool,
        truncated: bool,
    ) -> None:
        nxt = (action, *self.features(next_obs))
        target = reward + (0.0 if terminated else self.gamma * self.q[nxt].max())
        self.q[self.state][action] += self.alpha * (target - self.q[self.state][action])
        self.state = nxt
