"""Agents for the comparison with the babbler, and how their findings are scored.

- ``RandomAgent``: a uniform random walk over the 14 actions.
- ``QLearningAgent``: tabular Q-learning over a small state read off the
  observation (the last action, whether both inner touch sensors press, and
  whether an outer one does), ε-greedy; numpy only.

``explore`` runs an agent in episodes until a simulated-time budget is spent
and collects every *binding sequence* it produced: the behaviors since the
last reset-robot (or the episode's start), at most ``max_len`` of them, that
end with a behavior whose reward was 1. ``reproduction`` replays a sequence
from fresh placements, as the babbler re-tests its entries.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import gymnasium
import numpy as np

import binding_affordances as ba

TOUCH = slice(69, 74)  # left-inner, left-outer, right-inner, right-outer, palm (N)
INNER, OUTER = (0, 2), (1, 3)


class RandomAgent:
    """Draws every action uniformly."""

    name = "random"

    def __init__(self, n_actions: int, seed: int) -> None:
        self.n = n_actions
        self.rng = np.random.default_rng(seed)

    def start(self, obs: np.ndarray) -> None:
        pass

    def act(self) -> int:
        return int(self.rng.integers(self.n))

    def learn(self, action: int, reward: float, obs: np.ndarray, done: bool) -> None:
        pass


class QLearningAgent:
    """Tabular Q-learning; state = (last action, holding, opened against something)."""

    name = "q-learning"

    def __init__(
        self, n_actions: int, seed: int, alpha: float = 0.5, gamma: float = 0.9, epsilon: float = 0.2
    ) -> None:
        self.n = n_actions
        self.rng = np.random.default_rng(seed)
        self.q = np.zeros((n_actions + 1, 2, 2, n_actions))
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
        self.state = (n_actions, 0, 0)

    @staticmethod
    def features(obs: np.ndarray) -> tuple[int, int]:
        touch = obs[TOUCH]
        return int(all(touch[i] > 0.5 for i in INNER)), int(any(touch[i] > 0.5 for i in OUTER))

    def start(self, obs: np.ndarray) -> None:
        self.state = (self.n, *self.features(obs))

    def act(self) -> int:
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n))
        values = self.q[self.state]
        best = np.flatnonzero(values == values.max())
        return int(self.rng.choice(best))

    def learn(self, action: int, reward: float, obs: np.ndarray, done: bool) -> None:
        nxt = (action, *self.features(obs))
        target = reward + (0.0 if done else self.gamma * self.q[nxt].max())
        self.q[self.state][action] += self.alpha * (target - self.q[self.state][action])
        self.state = nxt


@dataclass
class Findings:
    """What an agent found within its budget."""

    behaviors: int = 0
    sim_seconds: float = 0.0
    first_binding: int | None = None
    bindings: int = 0
    sequences: Counter[tuple[str, ...]] = field(default_factory=Counter)


def explore(env: gymnasium.Env, agent, budget_s: float, seed: int, episode_len: int = 20, max_len: int = 4) -> Findings:
    """Runs ``agent`` in episodes of ``episode_len`` behaviors until ``budget_s``
    simulated seconds are spent (placements included)."""
    u = env.unwrapped
    found = Findings()
    obs, _ = env.reset(seed=seed)
    start = u.session_sim_time
    since_h0: list[str] = []
    steps = 0
    agent.start(obs)
    while u.session_sim_time - start < budget_s:
        a = agent.act()
        obs, reward, terminated, truncated, info = env.step(a)
        found.behaviors += 1
        steps += 1
        if a == 0:
            since_h0 = []
        else:
            since_h0.append(info["behavior"])
        done = terminated or truncated or steps >= episode_len
        agent.learn(a, float(reward), obs, terminated)
        if reward > 0 and a != 0:
            found.bindings += 1
            if found.first_binding is None:
                found.first_binding = found.behaviors
            found.sequences[tuple(since_h0[-max_len:])] += 1
        if done:
            obs, _ = env.reset()
            since_h0, steps = [], 0
            agent.start(obs)
    found.sim_seconds = u.session_sim_time - start
    return found


def reproduction(env: gymnasium.Env, sequence: tuple[str, ...], trials: int, seed: int) -> float:
    """The share of ``trials`` fresh placements on which h0 then ``sequence`` binds at its end."""
    u = env.unwrapped
    bound = 0
    env.reset(seed=seed)
    for t in range(trials):
        if t:
            env.reset()
        env.step(0)
        reward = 0.0
        for b in sequence:
            _, reward, terminated, _, _ = u.step_behavior(b)
            if terminated:
                reward = 0.0
                break
        bound += reward > 0
    return bound / trials


def make_env(object_name: str, **kwargs) -> gymnasium.Env:
    # No episode limit here: the agents end their own episodes.
    return ba.BindingAffordancesEnv(object=object_name, **kwargs)
