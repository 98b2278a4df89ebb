"""Agents against the babbler on the benchmark: the same budget per object, scored alike.

For every object, each agent (random, tabular Q-learning, and PPO or DQN
when stable-baselines3 is installed and ``--agents`` names them) and the
babbler under each of its strategies (``--strategies``) explore for
``--sim-minutes`` simulated minutes, ``--runs`` runs each (seeds from
``--seed``); every run is scored by ``binding_affordances.benchmark``'s
protocol (docs/benchmark.md), and the tables give each agent's summary.

    python py-client/examples/compare.py [--objects stick,beam] [--sim-minutes 30] [--runs 3]
"""

from __future__ import annotations

import argparse

import binding_affordances as ba
from binding_affordances import benchmark


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--objects", default="all", help="comma-separated names, or all")
    p.add_argument("--agents", default="random,q-learning", help="of random, q-learning, ppo, dqn")
    p.add_argument("--strategies", default="random,prerequisite,progress", help="the babbler's")
    p.add_argument("--sim-minutes", type=float, default=benchmark.DEFAULT_BUDGET_MINUTES)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    objects = list(ba.OBJECTS) if a.objects == "all" else a.objects.split(",")
    agents = [x for x in a.agents.split(",") if x] + [
        f"babbler-{s}" for s in a.strategies.split(",") if s
    ]
    for x in agents:
        if x not in benchmark.AGENTS:
            p.error(f"unknown agent {x!r}: choose from {', '.join(benchmark.AGENTS)}")
    summaries = []
    for obj in objects:
        for agent in agents:
            scores = []
            for r in range(a.runs):
                rec = benchmark.run_named(agent, obj, a.seed + r, a.sim_minutes)
                scores.append(benchmark.score(rec, benchmark.EVALUATION_SEEDS[r % 5]))
            summaries.append(benchmark.summarize(scores))
    print(benchmark.markdown(summaries))


if __name__ == "__main__":
    main()
