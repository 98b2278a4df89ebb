"""Stable-Baselines3 PPO on one object (optional: ``pip install './py-client[rl]'``).

    python py-client/examples/ppo.py --object stick --timesteps 20000

The observation is the flat Box(149,); episodes end after 20 behaviors
(``max_episode_steps=20``, shorter than the registration's 100). Training runs
through the embedded server in this process.
"""

from __future__ import annotations

import argparse

import gymnasium

import binding_affordances as ba


def main() -> None:
    try:
        from stable_baselines3 import PPO
    except ImportError as e:
        raise SystemExit("this example needs stable-baselines3: pip install './py-client[rl]'") from e

    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--object", default="stick", choices=ba.OBJECTS)
    p.add_argument("--timesteps", type=int, default=20_000)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    env = gymnasium.make("BindingAffordances-v0", object=a.object, max_episode_steps=20)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, seed=a.seed, verbose=1)
    model.learn(total_timesteps=a.timesteps)

    obs, _ = env.reset(seed=a.seed + 1)
    total = 0.0
    for _ in range(20):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(int(action))
        total += reward
        print(f"  {info['behavior']:<20} reward {reward:.0f}")
        if terminated or truncated:
            break
    print(f"greedy episode: {total:.0f} bindings")
    env.close()


if __name__ == "__main__":
    main()
