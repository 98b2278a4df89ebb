"""Vector environments: AsyncVectorEnv with the default start method (fork on
Linux) and with spawn; each worker runs its own client and embedded server."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import binding_affordances  # noqa: F401  (registers the env)


@pytest.mark.parametrize("context", [None, "spawn"])
def test_async_vector_env_steps_two_worlds(context):
    envs = gymnasium.vector.AsyncVectorEnv(
        [lambda: gymnasium.make("binding_affordances:BindingAffordances-v0", object="stick")] * 2,
        context=context,
    )
    obs, _ = envs.reset(seed=[3, 3])
    assert obs.shape == (2, 149) and np.array_equal(obs[0], obs[1])
    for a in (8, 13, 10):
        obs, rewards, terminated, truncated, infos = envs.step(np.array([a, a]))
    envs.close()
    assert rewards.tolist() == [1.0, 1.0]
    assert np.array_equal(obs[0], obs[1])
