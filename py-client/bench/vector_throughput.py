"""Throughput of the vector envs, side by side in one run; prints figures, asserts nothing.

For each configuration: behaviors per wall second and simulated seconds per
wall second, over ``--seconds`` of wall time after one warm-up behavior per
env, on the stick with an embedded server. Two workloads:

- ``same``: every env runs the same action from the same seed, so every
  behavior lasts as long in every env (the lock-step best case);
- ``random``: independent random actions per env (a lock-step step waits
  for its slowest behavior; the asynchronous mode does not wait).

Configurations: one ``BindingAffordancesEnv``; the native ``VectorEnv`` at
N = 1, 2, 4, 8, lock-step and asynchronous (``send``/``recv``, each env given
its next action as soon as it finishes); Gymnasium's ``AsyncVectorEnv`` at
N = 2 (one process and embedded server per env). Ratios are against the
single env of the same workload, measured in the same run.

    python py-client/bench/vector_throughput.py [--seconds 8] [--sizes 1,2,4,8]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from statistics import median

import gymnasium
import numpy as np

import binding_affordances  # noqa: F401  (registers the env)
from binding_affordances import BindingAffordancesEnv, VectorEnv

#: The workload ``same``: a grasp, a lift, turns, a drop, repeated.
CYCLE = (8, 13, 10, 1, 2, 3, 4, 0)


def actions_for(workload: str, rng: np.random.Generator, k: int, n: int) -> np.ndarray:
    if workload == "same":
        return np.full(n, CYCLE[k % len(CYCLE)])
    return rng.integers(0, 14, size=n)


def single(workload: str, seconds: float) -> tuple[float, float]:
    # No time limit, as the vector envs below; an object out of reach is
    # placed again (not counted as a behavior), as their autoreset does.
    env = BindingAffordancesEnv(object="stick")
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    env.step(0)
    behaviors, sim, k = 0, 0.0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        a = int(actions_for(workload, rng, k, 1)[0])
        before = env.session_sim_time
        _, _, terminated, _, _ = env.step(a)
        sim += env.session_sim_time - before
        behaviors += 1
        k += 1
        if terminated:
            env.reset()
    wall = time.perf_counter() - start
    env.close()
    return behaviors / wall, sim / wall


def lock_step(
    make: Callable[[int], gymnasium.vector.VectorEnv], n: int, workload: str, seconds: float
) -> tuple[float, float]:
    envs = make(n)
    seeds = [0] * n if workload == "same" else list(range(n))
    envs.reset(seed=seeds)
    rng = np.random.default_rng(1)
    envs.step(np.zeros(n, dtype=np.int64))
    last = np.zeros(n)
    behaviors, sim, k = 0, 0.0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        _, _, _, _, info = envs.step(actions_for(workload, rng, k, n).astype(np.int64))
        ran = np.asarray(info.get("_behavior", np.zeros(n, dtype=bool)))
        now = np.asarray(info["sim_time"], dtype=float)
        sim += float(np.sum(np.where(ran, now - last, 0.0)))
        last = np.where(ran, now, 0.0)
        behaviors += int(ran.sum())
        k += 1
    wall = time.perf_counter() - start
    envs.close()
    return behaviors / wall, sim / wall


def asynchronous(n: int, workload: str, seconds: float) -> tuple[float, float]:
    envs = VectorEnv(n, object="stick", max_episode_steps=None)
    seeds = [0] * n if workload == "same" else list(range(n))
    envs.reset(seed=seeds)
    rng = np.random.default_rng(1)
    step_of = np.zeros(n, dtype=np.int64)
    last = np.zeros(n)
    envs.send(np.zeros(n, dtype=np.int64))
    envs.recv(min_envs=n)
    behaviors, sim = 0, 0.0
    start = time.perf_counter()
    envs.send(np.array([actions_for(workload, rng, 0, 1)[0] for _ in range(n)], dtype=np.int64))
    while time.perf_counter() - start < seconds:
        _, _, _, _, info = envs.recv(min_envs=1)
        ids = info["env_id"]
        ran = np.asarray(info.get("_behavior", np.zeros(len(ids), dtype=bool)))
        now = np.asarray(info["sim_time"], dtype=float)
        sim += float(np.sum(np.where(ran, now - last[ids], 0.0)))
        last[ids] = np.where(ran, now, 0.0)
        behaviors += int(ran.sum())
        step_of[ids] += 1
        acts = [actions_for(workload, rng, int(step_of[i]), 1)[0] for i in ids]
        envs.send(np.asarray(acts, dtype=np.int64), env_ids=ids)
    wall = time.perf_counter() - start
    envs.close()
    return behaviors / wall, sim / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="wall seconds per configuration")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of every configuration")
    ap.add_argument("--sizes", default="1,2,4,8", help="the native vector env's N, comma-separated")
    args = ap.parse_args()
    if args.seconds <= 0:
        ap.error("--seconds must be positive")
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    try:
        sizes = [int(s) for s in args.sizes.split(",")]
    except ValueError:
        ap.error("--sizes: give integers such as 1,2,4,8")
    if any(not 1 <= s <= 256 for s in sizes):
        ap.error("--sizes: each N must be in 1..=256")

    def native(n: int) -> gymnasium.vector.VectorEnv:
        return VectorEnv(n, object="stick", max_episode_steps=None)

    def gym_async(n: int) -> gymnasium.vector.VectorEnv:
        return gymnasium.vector.AsyncVectorEnv([lambda: BindingAffordancesEnv(object="stick")] * n)

    configs: list[tuple[str, Callable[[str], tuple[float, float]]]] = [
        ("one env", lambda w: single(w, args.seconds))
    ]
    for n in sizes:
        configs.append(
            (f"VectorEnv N={n}, lock-step", lambda w, n=n: lock_step(native, n, w, args.seconds))
        )
        configs.append((f"VectorEnv N={n}, send/recv", lambda w, n=n: asynchronous(n, w, args.seconds)))
    configs.append(("AsyncVectorEnv N=2, lock-step", lambda w: lock_step(gym_async, 2, w, args.seconds)))

    print(f"{args.rounds} rounds of {args.seconds:g} s per configuration; medians over the rounds")
    print()
    print("| workload | configuration | behaviors/s | sim s / wall s | × one env (range) | sim × one env (range) |")
    print("|---|---|---|---|---|---|")
    for workload in ("same", "random"):
        runs: dict[str, list[tuple[float, float]]] = {name: [] for name, _ in configs}
        for _ in range(args.rounds):
            for name, run in configs:
                runs[name].append(run(workload))
        base = runs["one env"]
        for name, _ in configs:
            got = runs[name]
            ratio = [g[0] / b[0] for g, b in zip(got, base)]
            sim_ratio = [g[1] / b[1] for g, b in zip(got, base)]
            print(
                f"| {workload} | {name} | {median([g[0] for g in got]):.1f} | "
                f"{median([g[1] for g in got]):.1f} | {median(ratio):.2f} ({min(ratio):.2f}–{max(ratio):.2f}) | "
                f"{median(sim_ratio):.2f} ({min(sim_ratio):.2f}–{max(sim_ratio):.2f}) |",
                flush=True,
            )

if __name__ == "__main__":
    main()
