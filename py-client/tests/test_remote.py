"""An external ``sim-server`` process: the env over a real socket with a token,
the same worlds as the embedded server, and a wrong token refused."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from binding_affordances import errors

from .conftest import TOKEN

ACTIONS = (8, 13, 10, 2, 12)


def run(env, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in ACTIONS:
        obs, r, *_ = env.step(a)
        out.append(obs)
        rewards.append(r)
    return out, rewards


def test_external_server_gives_the_embedded_servers_worlds(external_server):
    remote = gymnasium.make(
        "BindingAffordances-v0", object="stick", address=external_server, token=TOKEN
    )
    local = gymnasium.make("BindingAffordances-v0", object="stick")
    assert remote.unwrapped._client.address == external_server
    assert local.unwrapped._client.embedded
    r_obs, r_rewards = run(remote, 21)
    l_obs, l_rewards = run(local, 21)
    remote.close()
    local.close()
    assert r_rewards == l_rewards and r_rewards[2] == 1.0
    for a, b in zip(r_obs, l_obs):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("token", [None, "wrong"])
def test_a_missing_or_wrong_token_is_refused(external_server, token):
    with pytest.raises(errors.AuthenticationError, match="token"):
        gymnasium.make("BindingAffordances-v0", address=external_server, token=token)
