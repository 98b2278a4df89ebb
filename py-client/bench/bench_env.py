"""Benchmarks of the Python environment; prints figures, asserts nothing.

1. ``env.step`` with the embedded server against the same behaviors through
   the Rust client (the babbler's ``GrpcEnv`` against a server embedded as the
   babbler embeds it), alternating, in one run: the ratio Python / Rust.
2. ``AsyncVectorEnv`` of 2 envs against one env measured just before it:
   the ratio of steps per second, per pair and the median.

    python py-client/bench/bench_env.py [--rounds 4] [--repeats 3] [--vector-steps 300]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium
import numpy as np

import binding_affordances as ba
from binding_affordances import _core

CYCLE = (0, 8, 13, 10, 1, 2, 3, 4, 5, 6, 11, 12, 7, 9)


def python_env_seconds(object_name: str, seed: int, actions: list[int]) -> tuple[float, int]:
    env = gymnasium.make("BindingAffordances-v0", object=object_name)
    env.reset(seed=seed)
    world_seed = env.unwrapped.world_seed
    total = 0.0
    for a in actions:
        t = time.perf_counter()
        env.step(a)
        total += time.perf_counter() - t
    env.close()
    return total, world_seed


def _make() -> gymnasium.Env:
    return gymnasium.make("binding_affordances:BindingAffordances-v0", object="stick")


def _actions(steps: int) -> np.ndarray:
    return np.random.default_rng(7).integers(0, 14, size=steps)


def _own_loop(args: tuple[int, int]) -> tuple[int, float, float]:
    """One env in world ``seed`` for ``steps`` steps, resetting as a vector
    env does (the step after an episode's end is its reset)."""
    seed, steps = args
    env = _make()
    env.reset(seed=seed)
    done = False
    start = time.time()
    for a in _actions(steps):
        if done:
            env.reset()
            done = False
        else:
            *_, terminated, truncated, _ = env.step(int(a))
            done = terminated or truncated
    end = time.time()
    env.close()
    return steps, start, end


def serial_rate(seeds: list[int], steps: int) -> float:
    """One env doing, one after another, the work the vector env shares out."""
    runs = [_own_loop((seed, steps)) for seed in seeds]
    return sum(r[0] for r in runs) / sum(r[2] - r[1] for r in runs)


def vector_rate(seeds: list[int], steps: int, context: str | None) -> float:
    envs = gymnasium.vector.AsyncVectorEnv([_make] * len(seeds), context=context)
    envs.reset(seed=seeds)
    t = time.perf_counter()
    for a in _actions(steps):
        envs.step(np.full(len(seeds), a))
    rate = len(seeds) * steps / (time.perf_counter() - t)
    envs.close()
    return rate


def free_running_rate(seeds: list[int], steps: int) -> float:
    """One process per world, each stepping its own env with no lock-step."""
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(len(seeds)) as pool:
        runs = pool.map(_own_loop, [(seed, steps) for seed in seeds])
    total = sum(r[0] for r in runs)
    return total / (max(r[2] for r in runs) - min(r[1] for r in runs))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=4, help="rounds of the 14 actions per measurement")
    p.add_argument("--repeats", type=int, default=3, help="alternating measurements of each figure")
    p.add_argument("--vector-steps", type=int, default=300, help="steps per env in the vector benchmark")
    p.add_argument("--object", default="dumbbell", choices=ba.OBJECTS)
    a = p.parse_args()
    if a.rounds < 1 or a.repeats < 1 or a.vector_steps < 1:
        p.error("--rounds, --repeats and --vector-steps must be at least 1")

    actions = list(CYCLE) * a.rounds
    print(f"env.step vs the Rust client: {a.object}, {len(actions)} behaviors per measurement")
    python_env_seconds(a.object, 0, actions[:14])  # warm-up
    for r in range(a.repeats):
        py, world_seed = python_env_seconds(a.object, r, actions)
        rust = sum(_core.bench_rust_steps(None, a.object, world_seed, actions))
        print(
            f"  run {r}: python env {py * 1e3:8.1f} ms, rust client {rust * 1e3:8.1f} ms, "
            f"ratio {py / rust:.3f}  ({py / len(actions) * 1e3:.2f} vs {rust / len(actions) * 1e3:.2f} ms/step)"
        )

    print(f"\nsteps per second, stick, {a.vector_steps} random behaviors per env")
    # Each figure is the ratio to one env doing the same work (the same
    # worlds, actions and resets, one after another) measured right before
    # it, over --repeats pairs: this machine's speed drifts between runs.
    # A vector step waits for its slowest env: in different worlds the same
    # behavior can take different times; in the same world it cannot.
    own, same = [1, 2], [1, 1]
    configs = (
        ("AsyncVectorEnv(2, fork,  own worlds) ", own, lambda: vector_rate(own, a.vector_steps, None)),
        ("AsyncVectorEnv(2, fork,  same world) ", same, lambda: vector_rate(same, a.vector_steps, None)),
        ("AsyncVectorEnv(2, spawn, own worlds) ", own, lambda: vector_rate(own, a.vector_steps, "spawn")),
        ("2 processes, own worlds, no lock-step", own, lambda: free_running_rate(own, a.vector_steps)),
    )
    for name, seeds, measure in configs:
        ratios = []
        for _ in range(a.repeats):
            one = serial_rate(seeds, a.vector_steps)
            two = measure()
            ratios.append(two / one)
            print(f"  {name}: {two:6.1f} steps/s, one env {one:6.1f} steps/s, {two / one:.2f}x")
        print(f"  {name}: median {statistics.median(ratios):.2f}x one env")


if __name__ == "__main__":
    main()
