"""A random agent on one object: the behaviors it tried, the bindings it saw.

    python py-client/examples/random_agent.py --object stick --steps 200
"""

from __future__ import annotations

import argparse

import gymnasium

import binding_affordances as ba


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--object", default="stick", choices=(*ba.OBJECTS, "random"))
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--address", default=None, help="a sim-server URL; default: an embedded server")
    a = p.parse_args()

    env = gymnasium.make("BindingAffordances-v0", object=a.object, address=a.address)
    env.action_space.seed(a.seed)
    obs, info = env.reset(seed=a.seed)
    total = 0.0
    for t in range(a.steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += reward
        if reward:
            inv = ", ".join(f"{k} {v:.2f} cm" for k, v in info["invariant_cm"].items())
            print(f"step {t:4d}  {info['behavior']:<20} bound  (I1 {inv})")
        if terminated or truncated:
            obs, info = env.reset()
    print(f"{total:.0f} bindings in {a.steps} behaviors on the {a.object}")
    env.close()


if __name__ == "__main__":
    main()
