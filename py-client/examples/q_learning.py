"""Tabular Q-learning on one object, scored by the benchmark, then its greedy policy from h0.

    python py-client/examples/q_learning.py --object stick --sim-minutes 10
"""

from __future__ import annotations

import argparse

import gymnasium

import binding_affordances as ba
from binding_affordances import benchmark
from binding_affordances.agents import QLearningAgent


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--object", default="stick", choices=ba.OBJECTS)
    p.add_argument("--sim-minutes", type=float, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    agent = QLearningAgent(a.seed)
    recording = benchmark.run_agent(agent, a.object, a.seed, a.sim_minutes)
    s = benchmark.score(recording)
    print(
        f"{s['behaviors']} behaviors, {s['bindings']} bindings, first after {s['first_binding_behaviors']}; "
        f"{s['discovered']} discovered affordances"
    )
    for c in s["candidates"]:
        if c["reliable"]:
            print(f"  {c['reproduced']}/{c['replays']}  {c['sequence']}")

    agent.epsilon = 0.0
    env = gymnasium.make("BindingAffordances-v0", object=a.object)
    obs, _ = env.reset(seed=a.seed + 1000)
    obs, *_ = env.step(0)
    agent.reset(obs)
    print("greedy policy from h0:")
    for _ in range(6):
        act = agent.act(obs)
        nxt, reward, terminated, truncated, info = env.step(act)
        agent.observe(obs, act, float(reward), nxt, terminated, truncated)
        obs = nxt
        print(f"  {info['behavior']:<20} reward {reward:.0f}")
        if terminated:
            break
    env.close()


if __name__ == "__main__":
    main()
