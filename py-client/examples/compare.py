"""RL agents against the babbler: the same simulated-time budget per object.

For every object, each agent (random, tabular Q-learning, and PPO when
stable-baselines3 is installed and ``--agents`` names it) and the babbler
under each of its strategies (``--strategies``: random, the paper's walk;
prerequisite; progress) explore for ``--sim-minutes`` simulated minutes. One table per object:

- *to first binding*: behaviors run until the first one that bound;
- *binding sequences*: distinct sequences found. For the babbler, its
  candidates (the shortest test sequence that reproduced each binding; its
  table's entries are those of them that reproduce reliably); for an
  agent, the behaviors since its last reset-robot, at most four, ending with
  a binding behavior;
- *reproduced*: each sequence replayed ``--trials`` times from h0 and fresh
  placements (apart from the budget; the babbler's own re-tests for it): the
  mean rate, and how many sequences reproduce at least 80 % of the time.

    python py-client/examples/compare.py [--objects stick,beam] [--sim-minutes 10]

The babbler is the workspace's binary (``cargo build --release -p babbler``
first, or give ``--babbler PATH``); it runs with its embedded server.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import binding_affordances as ba
from agents import Findings, QLearningAgent, RandomAgent, explore, make_env, reproduction

ROOT = Path(__file__).resolve().parents[2]




def run_ppo(object_name: str, budget_s: float, seed: int, max_len: int) -> Findings:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    env = make_env(object_name)
    u = env.unwrapped
    found = Findings()
    since: list[str] = []

    class Record(BaseCallback):
        def _on_step(self) -> bool:
            info = self.locals["infos"][0]
            found.behaviors += 1
            if info["behavior"] == "reset-robot":
                since.clear()
            else:
                since.append(info["behavior"])
            if self.locals["rewards"][0] > 0 and info["behavior"] != "reset-robot":
                found.bindings += 1
                found.first_binding = found.first_binding or found.behaviors
                found.sequences[tuple(since[-max_len:])] += 1
            if self.locals["dones"][0]:
                since.clear()
            return u.session_sim_time - start < budget_s

    import gymnasium

    wrapped = gymnasium.wrappers.TimeLimit(env, 20)
    model = PPO("MlpPolicy", wrapped, n_steps=128, batch_size=64, seed=seed, verbose=0)
    wrapped.reset(seed=seed)
    start = u.session_sim_time
    model.learn(total_timesteps=10**7, callback=Record())
    found.sim_seconds = u.session_sim_time - start
    env.close()
    return found


def score_agent(object_name: str, name: str, budget_s: float, seed: int, trials: int, limit: int) -> dict:
    env = make_env(object_name)
    if name == "random":
        found = explore(env, RandomAgent(env.action_space.n, seed), budget_s, seed)
    elif name == "q-learning":
        found = explore(env, QLearningAgent(env.action_space.n, seed), budget_s, seed)
    elif name == "ppo":
        found = run_ppo(object_name, budget_s, seed, 4)
    else:
        raise SystemExit(f"unknown agent {name!r}: choose random, q-learning, ppo")
    # Replay the most frequent sequences (at most `limit` of them).
    rates = [
        reproduction(env, seq, trials, seed + 7919 * (i + 1))
        for i, (seq, _) in enumerate(found.sequences.most_common(limit))
    ]
    env.close()
    return {
        "agent": name,
        "behaviors": found.behaviors,
        "sim_minutes": found.sim_seconds / 60,
        "first": found.first_binding,
        "sequences": len(found.sequences),
        "replayed": len(rates),
        "rate": float(np.mean(rates)) if rates else None,
        "reliable": sum(r >= 0.8 for r in rates),
    }


def run_babbler(
    binary: str, objects: list[str], minutes: float, seed: int, trials: int, strategy: str
) -> dict[str, dict]:
    with tempfile.TemporaryDirectory() as out:
        cmd = [binary, "learn", "--object", "all" if len(objects) == 7 else objects[0]]
        runs = [cmd] if len(objects) == 7 else [[binary, "learn", "--object", o] for o in objects]
        for c in runs:
            c += ["--sim-minutes", str(minutes), "--seed", str(seed), "--retests", str(trials), "--out", out]
            c += ["--strategy", strategy]
            subprocess.run(c, check=True, stdout=subprocess.DEVNULL)
        rows = {}
        for o in objects:
            t = json.loads((Path(out) / f"{o}.json").read_text())
            # Every sequence it found: the table's reliable entries and the
            # other candidates.
            found = t["entries"] + t.get("candidates", [])
            rates = [e["reproduction_rate"] for e in found if e["reproduction_rate"] is not None]
            rows[o] = {
                "agent": f"babbler ({strategy})",
                "behaviors": t["behaviors_run"],
                "sim_minutes": t["sim_seconds"] / 60,
                "first": t.get("first_binding_behaviors"),
                "sequences": len(found),
                "replayed": len(rates),
                "rate": float(np.mean(rates)) if rates else None,
                "reliable": sum(r >= 0.8 for r in rates),
            }
        return rows


def table(object_name: str, rows: list[dict]) -> str:
    lines = [
        f"### {object_name}",
        "",
        "| agent | behaviors | sim min | to first binding | binding sequences | mean reproduction (replayed) | reproduce ≥ 80 % |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        first = "—" if r["first"] is None else str(r["first"])
        rate = "—" if r["rate"] is None else f"{100 * r['rate']:.0f} % ({r['replayed']})"
        lines.append(
            f"| {r['agent']} | {r['behaviors']} | {r['sim_minutes']:.1f} | {first} | {r['sequences']} | {rate} | {r['reliable']} |"
        )
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--objects", default=",".join(ba.OBJECTS), help="comma-separated object names")
    p.add_argument("--agents", default="random,q-learning", help="comma-separated: random, q-learning, ppo")
    p.add_argument("--sim-minutes", type=float, default=10.0, help="budget per agent and object")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--trials", type=int, default=5, help="replays of each sequence")
    p.add_argument("--replay-limit", type=int, default=25, help="most frequent sequences replayed per agent")
    p.add_argument(
        "--strategies",
        default="random,prerequisite,progress",
        help="comma-separated: the babbler's strategies, a row each (random is the paper's)",
    )
    p.add_argument("--babbler", default=str(ROOT / "target" / "release" / "babbler"))
    a = p.parse_args()

    objects = [o.strip() for o in a.objects.split(",") if o.strip()]
    bad = [o for o in objects if o not in ba.OBJECTS]
    if bad:
        raise SystemExit(f"unknown objects {bad}: choose from {', '.join(ba.OBJECTS)}")
    if not Path(a.babbler).is_file():
        raise SystemExit(f"no babbler at {a.babbler}: run `cargo build --release -p babbler` or give --babbler")
    agents = [x.strip() for x in a.agents.split(",") if x.strip()]

    print(f"budget {a.sim_minutes:g} simulated minutes per agent and object, seed {a.seed}", file=sys.stderr)
    strategies = [x.strip() for x in a.strategies.split(",") if x.strip()]
    bad = [x for x in strategies if x not in ("random", "prerequisite", "progress")]
    if bad:
        raise SystemExit(f"unknown strategies {bad}: choose from random, prerequisite, progress")
    babbler = {s: run_babbler(a.babbler, objects, a.sim_minutes, a.seed, a.trials, s) for s in strategies}
    for o in objects:
        rows = [score_agent(o, name, a.sim_minutes * 60, a.seed, a.trials, a.replay_limit) for name in agents]
        rows.extend(babbler[s][o] for s in strategies)
        print(table(o, rows), end="\n\n", flush=True)


if __name__ == "__main__":
    main()
