"""The benchmark: the recorder's budget, a scripted agent scored twice the
same, the babbler recorded and scored by the same protocol, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binding_affordances import InvalidArgumentError, benchmark
from binding_affordances.agents import QLearningAgent, RandomAgent

GRASP = "touch-object(0) close-gripper lift-arm(+20)"


class Scripted:
    """Grasps and lifts, drops, and again: touch-object(0), close, lift, reset."""

    name = "scripted"

    def __init__(self) -> None:
        self.k = 0

    def act(self, obs: np.ndarray) -> int:
        a = (8, 13, 10, 0)[self.k % 4]
        self.k += 1
        return a


def test_the_recorder_ends_the_budget_and_refuses_more():
    env = benchmark.make_env("stick", budget_minutes=0.5, agent="scripted", seed=1)
    env.reset(seed=1)
    steps = 0
    while not env.exhausted:
        _, _, terminated, truncated, _ = env.step(8 if steps % 2 == 0 else 0)
        steps += 1
        if (terminated or truncated) and not env.exhausted:
            env.reset()
    assert truncated and env.clock >= 30.0
    with pytest.raises(benchmark.BudgetExhausted):
        env.step(0)
    rec = env.recording()
    env.close()
    assert sum(len(e) for e in rec["episodes"]) == steps
    times = [b["sim_seconds"] for e in rec["episodes"] for b in e]
    assert times == sorted(times) and times[-1] == pytest.approx(env.clock)
    with pytest.raises(InvalidArgumentError, match="budget_minutes"):
        benchmark.make_env("stick", budget_minutes=0)


def test_a_scripted_agent_is_scored_the_same_twice_and_finds_the_grasp():
    rec = benchmark.run_agent(Scripted(), "stick", seed=3, budget_minutes=2)
    a = benchmark.score(rec, benchmark.EVALUATION_SEEDS[0])
    b = benchmark.score(json.loads(json.dumps(rec)), benchmark.EVALUATION_SEEDS[0])
    assert a == b
    assert a["behaviors"] == sum(len(e) for e in rec["episodes"])
    assert a["bindings"] > 0 and a["first_binding_behaviors"] == 3
    reliable = [c["sequence"] for c in a["candidates"] if c["reliable"]]
    assert GRASP in reliable
    grasp = next(c for c in a["candidates"] if c["sequence"] == GRASP)
    lifts = sum(b["bound"] and b["behavior"] == "lift-arm(+20)" for e in rec["episodes"] for b in e)
    assert grasp["replays"] == 5 and grasp["times_found"] == lifts
    held = {f["finding"]: f["holds"] for f in a["findings"]}
    assert held["a grasp at -10, 0 or +10 ending in rotate-arm or lift-arm"]
    # The replays are the evaluation seed's: another seed, other placements.
    c = benchmark.score(rec, benchmark.EVALUATION_SEEDS[1])
    assert c["replay_sim_seconds"] != a["replay_sim_seconds"]


def test_the_babbler_is_scored_from_the_behaviors_it_ran():
    rec = benchmark.record_babbler("stick", seed=4, budget_minutes=3)
    assert rec["agent"] == "babbler (random)" and rec["episodes"]
    first = rec["episodes"][0]
    assert first[0]["behavior"] == "reset-robot"  # every walk starts from h0
    s = benchmark.score(rec)
    assert s["behaviors"] == sum(len(e) for e in rec["episodes"])
    assert s["sim_minutes"] <= 3.5
    with pytest.raises(InvalidArgumentError, match="strategy"):
        benchmark.record_babbler("stick", seed=4, strategy="greedy")


def test_bad_recordings_are_refused():
    with pytest.raises(InvalidArgumentError, match="recording"):
        benchmark.score({"object": "stick"})
    bad = {
        "object": "stick",
        "budget_sim_seconds": 60.0,
        "episodes": [[{"behavior": "wave", "bound": True, "sim_seconds": 1.0}]],
    }
    with pytest.raises(InvalidArgumentError, match="wave"):
        benchmark.score(bad)
    with pytest.raises(InvalidArgumentError, match="anvil"):
        benchmark.score({**bad, "object": "anvil", "episodes": []})
    past = [{"behavior": "b7", "bound": False, "sim_seconds": t} for t in (30.0, 60.0, 61.0)]
    with pytest.raises(InvalidArgumentError, match="budget"):
        benchmark.score({**bad, "episodes": [past]})
    back = [{"behavior": "b7", "bound": False, "sim_seconds": t} for t in (30.0, 20.0)]
    with pytest.raises(InvalidArgumentError, match="before"):
        benchmark.score({**bad, "episodes": [back]})


def test_the_cheap_agents_learn_and_curves_bin_rewards():
    q = QLearningAgent(seed=0)
    obs = np.zeros(149, dtype=np.float32)
    q.reset(obs)
    q.observe(obs, 13, 1.0, obs, False, False)
    assert q.q[(14, 0, 0)][13] == pytest.approx(0.5)  # alpha × the reward
    rec = benchmark.run_agent(QLearningAgent(seed=0), "stick", seed=0, budget_minutes=0.5)
    assert rec["agent"] == "q-learning" and rec["episodes"]
    r = benchmark.run_agent(RandomAgent(seed=0), "beam", seed=0, budget_minutes=0.5)
    assert r["object"] == "beam" and r["agent"] == "random"
    made = {
        "episodes": [
            [
                {"behavior": "b7", "bound": True, "sim_seconds": 10.0},
                {"behavior": "b7", "bound": False, "sim_seconds": 50.0},
                {"behavior": "b7", "bound": True, "sim_seconds": 70.0},
            ]
        ]
    }
    assert benchmark.curve(made) == [(1.0, 0.5), (2.0, 1.0)]


def test_summaries_state_findings_with_their_intervals():
    lo, hi = benchmark.wilson(27, 30)
    assert 0.743 < lo < 0.745 and 0.965 < hi < 0.966
    assert benchmark.wilson(0, 30)[0] == 0.0
    with pytest.raises(InvalidArgumentError):
        benchmark.wilson(3, 2)
    rows = [
        {
            "object": "stick",
            "agent": "a",
            "behaviors": 10,
            "sim_minutes": 30.0,
            "first_binding_sim_minutes": m,
            "discovered": d,
            "findings": [{"finding": "f", "holds": h}],
        }
        for m, d, h in [(1.0, 2, True), (None, 0, False), (3.0, 4, True)]
    ]
    s = benchmark.summarize(rows)
    assert s["runs_with_a_binding"] == 2 and s["first_binding_minutes_median"] == 2.0
    assert s["findings"][0]["runs_holding"] == 2 and s["discovered_min_max"] == [0, 4]


def test_the_command_writes_json_and_markdown(tmp_path):
    code = benchmark.main(
        ["--agent", "random", "--objects", "stick", "--runs", "2", "--budget-minutes", "0.5", "--out", str(tmp_path)]
    )
    assert code == 0
    data = json.loads((tmp_path / "random" / "stick.json").read_text())
    assert data["summary"]["runs"] == 2 and len(data["scores"]) == 2
    assert data["made"]["evaluation_seeds"] == list(benchmark.EVALUATION_SEEDS)
    assert "| random | 2 |" in (tmp_path / "random" / "report.md").read_text()
    with pytest.raises(SystemExit):
        benchmark.main(["--agent", "random", "--objects", "anvil", "--out", str(tmp_path)])
