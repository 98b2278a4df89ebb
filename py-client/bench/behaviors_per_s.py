"""Behaviors per wall second through the Python env; prints figures, asserts nothing.

One env with its embedded server, random actions from a fixed stream, each
object in turn; an episode that ends is reset (its reset not counted as a
behavior but timed with the rest). Run it on one core to compare builds:

    taskset -c 0 python py-client/bench/behaviors_per_s.py [--steps 300] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import binding_affordances  # noqa: F401  (registers the env)

OBJECTS = ("stick", "spindle", "mallet", "dumbbell", "beam", "h-frame", "pi-frame")


def rate(object_name: str, steps: int, seed: int) -> float:
    """Behaviors per wall second, resets included in the time."""
    env = gymnasium.make("BindingAffordances-v0", object=object_name)
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, 14, size=steps)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(int(a))
        if terminated or truncated:
            env.reset()
    wall = time.perf_counter() - start
    env.close()
    return steps / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300, help="behaviors per object")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.steps < 1:
        ap.error("--steps must be at least 1")
    total_steps, total_wall = 0, 0.0
    for name in OBJECTS:
        r = rate(name, args.steps, args.seed)
        total_steps += args.steps
        total_wall += args.steps / r
        print(f"{name}: {r:.1f} behaviors/s")
    print(f"all: {total_steps / total_wall:.1f} behaviors/s over {total_steps} behaviors")


if __name__ == "__main__":
    main()
