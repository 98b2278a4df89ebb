"""Tabular Q-learning on one object, then its greedy policy from h0.

    python py-client/examples/q_learning.py --object stick --sim-minutes 10
"""

from __future__ import annotations

import argparse

import binding_affordances as ba
from agents import QLearningAgent, explore, make_env


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--object", default="stick", choices=ba.OBJECTS)
    p.add_argument("--sim-minutes", type=float, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    env = make_env(a.object)
    agent = QLearningAgent(env.action_space.n, a.seed)
    found = explore(env, agent, a.sim_minutes * 60, a.seed)
    print(
        f"{found.behaviors} behaviors, {found.bindings} bindings, first after {found.first_binding}; "
        f"{len(found.sequences)} distinct binding sequences"
    )
    for seq, n in found.sequences.most_common(5):
        print(f"  {n:4d} x  {' '.join(seq)}")

    agent.epsilon = 0.0
    obs, _ = env.reset(seed=a.seed + 1000)
    obs, *_ = env.step(0)
    agent.start(obs)
    print("greedy policy from h0:")
    for _ in range(6):
        act = agent.act()
        obs, reward, terminated, _, info = env.step(act)
        agent.learn(act, float(reward), obs, terminated)
        print(f"  {info['behavior']:<20} reward {reward:.0f}")
        if terminated:
            break
    env.close()


if __name__ == "__main__":
    main()
