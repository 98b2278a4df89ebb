"""The affordance-discovery benchmark: any agent scored the way the paper scores the babbler.

An agent explores one object within a budget of simulated minutes (30, the
paper's), through its own loop — training included — on an env wrapped in a
``Recorder``. The recorder keeps every behavior the agent ran and whether it
bound. The score is made from that recording alone (docs/benchmark.md):

1. every behavior that bound (reset-robot excepted) is a *binding*;
2. for each, the windows since the last reset-robot (or the episode's start)
   that end in it — its last behavior, its last two, … up to 4 — are
   replayed shortest first from a fresh placement and h0; the first whose
   last behavior binds again is the binding's *candidate* (a binding with
   the same last behaviors as one tried before takes that try's result);
3. each distinct candidate is replayed 5 times more from fresh placements;
   those binding in ≥ 80 % of them are the agent's *discovered
   affordances*, and the paper's findings (docs/babbler.md) are checked on them.

Replays are outside the budget, reported apart, and seeded by the published
evaluation seed (``EVALUATION_SEEDS``) and their order, so a recording
scores the same twice, bit for bit. The babbler is scored by the same
protocol from the behaviors it ran (``record_babbler``).

    python -m binding_affordances.benchmark --agent random --objects all --runs 30 --out results/rl
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

import gymnasium
import numpy as np
import numpy.typing as npt

from . import _core
from .agents import QLearningAgent, RandomAgent
from .env import OBJECTS, BindingAffordancesEnv
from .errors import InvalidArgumentError

__all__ = [
    "DEFAULT_BUDGET_MINUTES",
    "EPISODE_STEPS",
    "EVALUATION_SEEDS",
    "Agent",
    "BudgetExhausted",
    "Recorder",
    "curve",
    "make_env",
    "markdown",
    "record_babbler",
    "run_agent",
    "run_named",
    "score",
    "summarize",
    "wilson",
]

#: The published evaluation seeds: run ``r`` is scored with ``EVALUATION_SEEDS[r % 5]``.
EVALUATION_SEEDS: tuple[int, ...] = tuple(_core.EVALUATION_SEEDS)
#: The paper's budget per object, simulated minutes.
DEFAULT_BUDGET_MINUTES = 30.0
#: Behaviors per episode of the benchmark's env (then a fresh placement).
EPISODE_STEPS = 20


class Agent(Protocol):
    """Anything that picks an action from an observation."""

    def act(self, obs: npt.NDArray[np.float32]) -> int: ...


class BudgetExhausted(InvalidArgumentError):
    """A step after the agent's budget was spent."""


def _check_budget(budget_minutes: Any) -> None:
    if isinstance(budget_minutes, bool) or not isinstance(budget_minutes, (int, float)) or not (
        math.isfinite(budget_minutes) and budget_minutes > 0
    ):
        raise InvalidArgumentError(
            f"budget_minutes={budget_minutes!r}: give a positive number of simulated minutes"
        )


class Recorder(gymnasium.Wrapper[Any, Any, Any, Any]):
    """Records every behavior an agent runs on ``env`` and ends its budget.

    The budget's clock is the simulated time of the env's session since the
    first reset: behaviors and the placements of later resets. The step that
    spends the budget is returned truncated, and ``exhausted`` turns True;
    any step after it raises ``BudgetExhausted`` (a training loop should
    stop on ``exhausted``; ``sb3_callback`` does so for Stable-Baselines3).
    """

    def __init__(
        self,
        env: gymnasium.Env[Any, Any],
        budget_minutes: float = DEFAULT_BUDGET_MINUTES,
        agent: str = "",
        seed: int | None = None,
    ) -> None:
        _check_budget(budget_minutes)
        if not isinstance(env.unwrapped, BindingAffordancesEnv):
            raise InvalidArgumentError("Recorder wraps a BindingAffordances-v0 env")
        super().__init__(env)
        self.budget_s = float(budget_minutes) * 60.0
        self.agent_name = agent
        self.agent_seed = seed
        self.clock = 0.0
        self.exhausted = False
        self.episodes: list[list[dict[str, Any]]] = []
        self.rewards: list[float] = []
        self._last_time: float | None = None

    def _tick(self) -> None:
        now = float(self.env.unwrapped.session_sim_time)  # type: ignore[attr-defined]
        if self._last_time is not None and now >= self._last_time:
            self.clock += now - self._last_time
        self._last_time = now

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        if self.exhausted:
            raise BudgetExhausted("the budget is spent: the recording is complete")
        obs, info = self.env.reset(**kwargs)
        if self._last_time is None:
            # The budget starts after the first placement.
            self._last_time = float(self.env.unwrapped.session_sim_time)  # type: ignore[attr-defined]
        else:
            self._tick()
            # A placement may spend what was left: no behavior after it.
            self.exhausted = self.clock >= self.budget_s
        if not self.episodes or self.episodes[-1]:
            self.episodes.append([])
        return obs, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        if self.exhausted:
            raise BudgetExhausted("the budget is spent: the recording is complete")
        if not self.episodes:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._tick()
        self.episodes[-1].append(
            {"behavior": info["behavior"], "bound": bool(info["bound"]), "sim_seconds": self.clock}
        )
        self.rewards.append(float(reward))
        if self.clock >= self.budget_s:
            self.exhausted = True
            truncated = True
        return obs, reward, terminated, truncated, info

    def recording(self) -> dict[str, Any]:
        """What the agent ran, as ``score`` takes it."""
        u = self.env.unwrapped
        return {
            "object": u._object or u.object_choice,  # type: ignore[attr-defined]
            "agent": self.agent_name,
            "seed": self.agent_seed,
            "budget_sim_seconds": self.budget_s,
            "detect": u.detect,  # type: ignore[attr-defined]
            "i2_threshold": u.i2_threshold,  # type: ignore[attr-defined]
            "episodes": [e for e in self.episodes if e],
        }


def make_env(
    object: str,
    budget_minutes: float = DEFAULT_BUDGET_MINUTES,
    agent: str = "",
    seed: int | None = None,
    episode_steps: int = EPISODE_STEPS,
    **env_kwargs: Any,
) -> Recorder:
    """The benchmark's env: ``BindingAffordances-v0`` with ``object``, episodes
    of ``episode_steps`` behaviors, in a ``Recorder`` of ``budget_minutes``."""
    if object not in OBJECTS and "objects" not in env_kwargs:
        raise InvalidArgumentError(f"object={object!r}: choose one of {', '.join(OBJECTS)}")
    _check_budget(budget_minutes)
    env = gymnasium.make(
        "BindingAffordances-v0", object=object, max_episode_steps=episode_steps, **env_kwargs
    )
    return Recorder(env, budget_minutes, agent=agent, seed=seed)


def run_agent(
    agent: Agent,
    object: str,
    seed: int,
    budget_minutes: float = DEFAULT_BUDGET_MINUTES,
    episode_steps: int = EPISODE_STEPS,
    name: str | None = None,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """Runs ``agent`` (``act(obs)``, and ``reset(obs)`` / ``observe(...)`` when
    it has them) on ``object`` until the budget is spent; its recording."""
    label = name or getattr(agent, "name", type(agent).__name__)
    env = make_env(object, budget_minutes, label, seed, episode_steps, **env_kwargs)
    try:
        obs, _ = env.reset(seed=seed)
        start: Callable[[Any], None] | None = getattr(agent, "reset", None)
        observe = getattr(agent, "observe", None)
        if start:
            start(obs)
        while not env.exhausted:
            a = int(agent.act(obs))
            nxt, reward, terminated, truncated, _ = env.step(a)
            if observe:
                observe(obs, a, float(reward), nxt, terminated, truncated)
            obs = nxt
            if (terminated or truncated) and not env.exhausted:
                obs, _ = env.reset()
                if start:
                    start(obs)
        return env.recording()
    finally:
        env.close()


def record_babbler(
    object: str,
    seed: int,
    strategy: str = "random",
    budget_minutes: float = DEFAULT_BUDGET_MINUTES,
    detect: str = "paper",
    address: str | None = None,
) -> dict[str, Any]:
    """Runs the babbler (``strategy``: random, prerequisite or progress) on
    ``object`` and returns the behaviors it ran as a recording."""
    text = _core.record_babbler(
        object, seed, float(budget_minutes) * 60.0, strategy, detect, address=address
    )
    value: dict[str, Any] = json.loads(text)
    return value


def score(
    recording: dict[str, Any],
    evaluation_seed: int = EVALUATION_SEEDS[0],
    address: str | None = None,
) -> dict[str, Any]:
    """Scores ``recording`` by the protocol with ``evaluation_seed``; the score
    as a dict (behaviors, sim_minutes, bindings, first binding, candidates
    with their replays, discovered, findings, replay time)."""
    text = _core.score_recording(json.dumps(recording), int(evaluation_seed), address=address)
    value: dict[str, Any] = json.loads(text)
    return value


def curve(recording: dict[str, Any], bin_minutes: float = 1.0) -> list[tuple[float, float]]:
    """Reward per behavior against simulated minutes: ``(bin end, mean reward)``
    per bin of ``bin_minutes`` that has behaviors."""
    sums: dict[int, list[float]] = {}
    for episode in recording["episodes"]:
        for b in episode:
            k = int(b["sim_seconds"] / 60.0 / bin_minutes)
            sums.setdefault(k, []).append(1.0 if b["bound"] else 0.0)
    return [((k + 1) * bin_minutes, float(np.mean(v))) for k, v in sorted(sums.items())]


def wilson(k: int, n: int) -> tuple[float, float]:
    """The Wilson 95 % interval of k successes in n (the babbler's own)."""
    return _core.wilson_interval(k, n)


def summarize(scores: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One agent on one object over runs: medians with their ranges, and each
    finding as k/n with its Wilson interval."""
    n = len(scores)
    if n == 0:
        raise InvalidArgumentError("summarize: no scores")
    firsts = [s["first_binding_sim_minutes"] for s in scores if s["first_binding_sim_minutes"] is not None]
    findings: dict[str, int] = {}
    for s in scores:
        for f in s["findings"]:
            findings[f["finding"]] = findings.get(f["finding"], 0) + int(f["holds"])
    discovered = [s["discovered"] for s in scores]
    return {
        "object": scores[0]["object"],
        "agent": scores[0]["agent"],
        "runs": n,
        "behaviors_median": float(np.median([s["behaviors"] for s in scores])),
        "sim_minutes_median": float(np.median([s["sim_minutes"] for s in scores])),
        "runs_with_a_binding": len(firsts),
        "first_binding_minutes_median": float(np.median(firsts)) if firsts else None,
        "discovered_mean": float(np.mean(discovered)),
        "discovered_sd": float(np.std(discovered, ddof=1)) if n > 1 else 0.0,
        "discovered_min_max": [int(min(discovered)), int(max(discovered))],
        "findings": [
            {"finding": f, "runs_holding": k, "runs": n, "interval": list(wilson(k, n))}
            for f, k in findings.items()
        ],
    }


def markdown(summaries: Sequence[dict[str, Any]]) -> str:
    """A Markdown table per object of agents' summaries."""
    out: list[str] = []
    by_object: dict[str, list[dict[str, Any]]] = {}
    for s in summaries:
        by_object.setdefault(s["object"], []).append(s)
    for obj, rows in by_object.items():
        out.append(f"### {obj}\n")
        out.append(
            "| agent | runs | behaviors (median) | sim min (median) | runs with a binding | "
            "first binding, sim min (median) | discovered (mean ± sd, range) | findings held (k/n, 95 % interval) |"
        )
        out.append("|---|---|---|---|---|---|---|---|")
        for s in rows:
            first = s["first_binding_minutes_median"]
            held = "; ".join(
                f"{f['finding']}: {f['runs_holding']}/{f['runs']} ({f['interval'][0]:.2f}–{f['interval'][1]:.2f})"
                for f in s["findings"]
            )
            lo, hi = s["discovered_min_max"]
            out.append(
                f"| {s['agent']} | {s['runs']} | {s['behaviors_median']:.0f} | {s['sim_minutes_median']:.1f} | "
                f"{s['runs_with_a_binding']}/{s['runs']} | {'—' if first is None else f'{first:.1f}'} | "
                f"{s['discovered_mean']:.1f} ± {s['discovered_sd']:.1f} ({lo}–{hi}) | {held} |"
            )
        out.append("")
    return "\n".join(out)


def _sb3_agent(
    algo: str, object: str, seed: int, budget_minutes: float, **env_kwargs: Any
) -> dict[str, Any]:
    """Trains a Stable-Baselines3 ``algo`` (PPO or DQN, MlpPolicy, default
    hyperparameters) on the recorded env until the budget is spent."""
    try:
        import stable_baselines3 as sb3  # type: ignore[import-not-found]
        from stable_baselines3.common.callbacks import BaseCallback  # type: ignore[import-not-found]
    except ImportError as e:  # pragma: no cover - the optional extra
        raise InvalidArgumentError(
            f"--agent {algo.lower()} needs Stable-Baselines3: pip install './py-client[rl]'"
        ) from e

    env = make_env(object, budget_minutes, algo.lower(), seed, **env_kwargs)

    class StopAtBudget(BaseCallback):  # type: ignore[misc]
        def _on_step(self) -> bool:
            return not env.exhausted

    model = getattr(sb3, algo)("MlpPolicy", env, seed=seed, verbose=0, device="cpu")
    try:
        model.learn(total_timesteps=10**9, callback=StopAtBudget())
    except BudgetExhausted:
        pass
    finally:
        env.close()
    return env.recording()


def run_named(
    agent: str, object: str, seed: int, budget: float, address: str | None = None
) -> dict[str, Any]:
    """Runs one of ``AGENTS`` by name on ``object`` with ``seed`` and a budget of
    ``budget`` simulated minutes; its recording."""
    kw: dict[str, Any] = {} if address is None else {"address": address}
    if agent == "random":
        return run_agent(RandomAgent(seed), object, seed, budget, **kw)
    if agent == "q-learning":
        return run_agent(QLearningAgent(seed), object, seed, budget, **kw)
    if agent in ("ppo", "dqn"):
        return _sb3_agent(agent.upper(), object, seed, budget, **kw)
    if agent.startswith("babbler-"):
        return record_babbler(object, seed, agent.removeprefix("babbler-"), budget, address=address)
    raise InvalidArgumentError(f"unknown agent {agent!r}")


AGENTS = ("random", "q-learning", "ppo", "dqn", "babbler-random", "babbler-prerequisite", "babbler-progress")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m binding_affordances.benchmark",
        description="Score agents' discovered affordances the way the paper would (docs/benchmark.md).",
    )
    ap.add_argument("--agent", choices=AGENTS, help="the agent to run and score")
    ap.add_argument(
        "--report",
        type=Path,
        metavar="DIR",
        help="instead: write DIR/report.md from every DIR/<agent>/<object>.json",
    )
    ap.add_argument("--objects", default="all", help="comma-separated object names, or all")
    ap.add_argument("--runs", type=int, default=30, help="runs per object (seeds seed..seed+runs-1)")
    ap.add_argument("--seed", type=int, default=0, help="the first run's agent seed")
    ap.add_argument("--budget-minutes", type=float, default=DEFAULT_BUDGET_MINUTES)
    ap.add_argument("--out", type=Path, help="directory for <agent>/<object>.json and report.md")
    ap.add_argument("--address", default=None, help="a sim-server URL (default: an embedded server)")
    ap.add_argument("--curves", action="store_true", help="also keep each run's reward curve (1-minute bins)")
    args = ap.parse_args(argv)
    if args.report is not None:
        return write_report(args.report)
    if args.agent is None or args.out is None:
        ap.error("give --agent and --out (or --report DIR)")
    objects = list(OBJECTS) if args.objects == "all" else args.objects.split(",")
    bad = [o for o in objects if o not in OBJECTS]
    if bad:
        ap.error(f"--objects: unknown {', '.join(bad)}; choose from {', '.join(OBJECTS)} or all")
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    if args.seed < 0:
        ap.error("--seed must be ≥ 0")
    if not (math.isfinite(args.budget_minutes) and args.budget_minutes > 0):
        ap.error("--budget-minutes must be a positive number")
    out = args.out / args.agent
    out.mkdir(parents=True, exist_ok=True)
    version = _spec_version(args.address)
    summaries = []
    for obj in objects:
        scores = []
        for r in range(args.runs):
            seed = args.seed + r
            rec = run_named(args.agent, obj, seed, args.budget_minutes, args.address)
            s = score(rec, EVALUATION_SEEDS[r % len(EVALUATION_SEEDS)], address=args.address)
            if args.curves:
                s["curve"] = curve(rec)
            scores.append(s)
            print(
                f"{args.agent} {obj} run {r}: {s['behaviors']} behaviors, {s['bindings']} bindings, "
                f"{s['discovered']} discovered",
                file=sys.stderr,
            )
        summary = summarize(scores)
        summaries.append(summary)
        made = {
            "package": "binding-affordances",
            "command": " ".join(["python -m binding_affordances.benchmark", *(argv or sys.argv[1:])]),
            "evaluation_seeds": list(EVALUATION_SEEDS),
            "episode_steps": EPISODE_STEPS,
            "spec_version": version,
        }
        (out / f"{obj}.json").write_text(
            json.dumps({"made": made, "summary": summary, "scores": scores}, indent=1) + "\n"
        )
    (out / "report.md").write_text(markdown(summaries) + "\n")
    print(markdown(summaries))
    return 0


def write_report(root: Path) -> int:
    """Writes ``root/report.md``: every agent's summary per object, from the
    ``root/<agent>/<object>.json`` files."""
    summaries = []
    for path in sorted(root.glob("*/*.json")):
        data = json.loads(path.read_text())
        if "summary" in data:
            summaries.append(data["summary"])
    if not summaries:
        print(f"{root}: no benchmark results", file=sys.stderr)
        return 1
    order = {o: i for i, o in enumerate(OBJECTS)}
    summaries.sort(key=lambda s: (order.get(s["object"], len(order)), s["agent"]))
    text = markdown(summaries)
    (root / "report.md").write_text(text + "\n")
    print(text)
    return 0


def _spec_version(address: str | None) -> str:
    c = _core.Client(address=address)
    try:
        version: str = c.spec()["version"]
        return version
    finally:
        c.close()


if __name__ == "__main__":
    raise SystemExit(main())

