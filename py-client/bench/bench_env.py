"""Benchmarks of the Python environment; prints figures, asserts nothing.

1. ``env.step`` with the embedded server against the same behaviors through
   the Rust client (the babbler's ``GrpcEnv`` against a server embedded as the
   babbler embeds it), alternating, in one run: the ratio Python / Rust.
2. ``AsyncVectorEnv`` of 2 envs against one env: steps per second.

    python py-client/bench/bench_env.py [--rounds 4] [--vector-steps 150]
"""

from __future__ import annotations

import argparse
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


def vector_rate(n: int, steps: int, context: str | None, same_world: bool = False) -> float:
    rng = np.random.default_rng(7)
    actions = rng.integers(0, 14, size=steps)
    make = lambda: gymnasium.make("binding_affordances:BindingAffordances-v0", object="stick")  # noqa: E731
    if n == 1:
        env = make()
        env.reset(seed=1)
        t = time.perf_counter()
        for a in actions:
            *_, terminated, truncated, _ = env.step(int(a))
            if terminated or truncated:
                env.reset()
        rate = steps / (time.perf_counter() - t)
        env.close()
        return rate
    envs = gymnasium.vector.AsyncVectorEnv([make] * n, context=context)
    envs.reset(seed=[1] * n if same_world else list(range(1, n + 1)))
    t = time.perf_counter()
    for a in actions:
        envs.step(np.full(n, a))
    rate = n * steps / (time.perf_counter() - t)
    envs.close()
    return rate


def _own_loop(args: tuple[int, int]) -> tuple[int, float, float]:
    seed, steps = args
    rng = np.random.default_rng(7)
    env = gymnasium.make("binding_affordances:BindingAffordances-v0", object="stick")
    env.reset(seed=seed)
    start = time.time()
    for a in rng.integers(0, 14, size=steps):
        *_, terminated, truncated, _ = env.step(int(a))
        if terminated or truncated:
            env.reset()
    end = time.time()
    env.close()
    return steps, start, end


def free_running_rate(n: int, steps: int) -> float:
    """n processes, each stepping its own env with no lock-step between them."""
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(n) as pool:
        runs = pool.map(_own_loop, [(seed, steps) for seed in range(1, n + 1)])
    total = sum(r[0] for r in runs)
    return total / (max(r[2] for r in runs) - min(r[1] for r in runs))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=4, help="rounds of the 14 actions per measurement")
    p.add_argument("--repeats", type=int, default=3, help="alternating Python/Rust measurements")
    p.add_argument("--vector-steps", type=int, default=150, help="steps per env in the vector benchmark")
    p.add_argument("--object", default="dumbbell", choices=ba.OBJECTS)
    a = p.parse_args()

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
    one = vector_rate(1, a.vector_steps, None)
    print(f"  one env:                  {one:7.1f} steps/s")
    # A vector step waits for its slowest env: with different worlds the same
    # behavior can take different times; with the same world it cannot.
    for context, same in ((None, False), (None, True), ("spawn", False)):
        two = vector_rate(2, a.vector_steps, context, same)
        worlds = "same world" if same else "own worlds"
        print(
            f"  AsyncVectorEnv(2, {context or 'fork':5}, {worlds}): {two:7.1f} steps/s = {two / one:.2f}x one env"
        )
    free = free_running_rate(2, a.vector_steps)
    print(f"  2 processes, own worlds, no lock-step:  {free:7.1f} steps/s = {free / one:.2f}x one env")


if __name__ == "__main__":
    main()
