"""The native ``VectorEnv``: shapes, seeding against the single env, both
autoreset modes, truncation, the asynchronous send/recv, errors, and
sessions spread over remote servers."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode

import binding_affordances
from binding_affordances import InvalidArgumentError, VectorEnv

from .conftest import TOKEN

GRASP = (8, 13, 10)


def single_run(seed, actions, object="stick"):
    env = gymnasium.make("BindingAffordances-v0", object=object)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, *_ = env.step(a)
        out.append(obs)
        rewards.append(r)
    env.close()
    return out, rewards


def test_make_vec_gives_the_native_vector_env_with_batched_spaces():
    envs = gymnasium.make_vec(
        "BindingAffordances-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    try:
        assert isinstance(envs.unwrapped, VectorEnv)
        assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
        assert envs.unwrapped.max_episode_steps == 100  # from the registration
        assert envs.observation_space.shape == (3, 149)
        assert envs.single_action_space == gymnasium.spaces.Discrete(14)
        obs, infos = envs.reset(seed=0)
        assert obs.shape == (3, 149) and obs.dtype == np.float32
        assert envs.observation_space.contains(obs)
        assert infos["_object"].all() and list(infos["object"]) == ["stick"] * 3
        obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
        assert envs.observation_space.contains(obs)
        assert rewards.shape == (3,) and rewards.dtype == np.float64
        assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
        assert infos["_bound"].all() and infos["invariant_cm"]["arm"].shape == (3,)
    finally:
        envs.close()


def test_each_env_replays_the_single_env_of_its_seed_bit_for_bit():
    envs = VectorEnv(2, object=["stick", "dumbbell"])
    obs, infos = envs.reset(seed=[11, 12])
    outs = [[obs[0]], [obs[1]]]
    rewards = []
    for a in GRASP:
        obs, r, *_ = envs.step(np.array([a, a]))
        outs[0].append(obs[0])
        outs[1].append(obs[1])
        rewards.append(r.copy())
    # Reset again from the same seeds: the same worlds.
    again, _ = envs.reset(seed=[11, 12])
    envs.close()
    for i, (seed, obj) in enumerate([(11, "stick"), (12, "dumbbell")]):
        expected, single_rewards = single_run(seed, GRASP, obj)
        assert all(np.array_equal(a, b) for a, b in zip(outs[i], expected)), obj
        assert [r[i] for r in rewards] == single_rewards
        assert np.array_equal(again[i], expected[0])
    assert rewards[-1].tolist() == [1.0, 1.0]  # both lifted


def test_an_integer_seed_gives_env_i_the_seed_plus_i():
    envs = VectorEnv(2)
    a, _ = envs.reset(seed=7)
    b, _ = envs.reset(seed=[7, 8])
    envs.close()
    assert np.array_equal(a, b) and not np.array_equal(a[0], a[1])


def test_next_step_autoreset_truncates_then_resets_on_the_next_step():
    envs = VectorEnv(2, max_episode_steps=2)
    first, _ = envs.reset(seed=3)
    envs.step(np.array([8, 8]))
    obs, rewards, terminated, truncated, _ = envs.step(np.array([13, 13]))
    assert truncated.tolist() == [True, True] and not terminated.any()
    # The next step resets instead of stepping: reward 0, a fresh world.
    obs, rewards, terminated, truncated, infos = envs.step(np.array([10, 10]))
    assert rewards.tolist() == [0.0, 0.0] and not truncated.any()
    assert infos["sim_time"].tolist() == [0.0, 0.0]
    assert "behavior" not in infos
    assert not np.array_equal(obs[0], first[0])  # a new placement
    envs.close()


def test_same_step_autoreset_returns_the_new_episode_and_the_final_obs():
    envs = VectorEnv(2, max_episode_steps=2, autoreset_mode="same_step")
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    envs.reset(seed=3)
    envs.step(np.array([8, 8]))
    obs, rewards, terminated, truncated, infos = envs.step(np.array([13, 13]))
    assert truncated.tolist() == [True, True]
    assert infos["_final_obs"].all() and infos["final_obs"].shape == (2,)
    assert infos["final_info"]["behavior"].tolist() == ["close-gripper"] * 2
    assert not np.array_equal(obs[0], infos["final_obs"][0])
    assert infos["sim_time"].tolist() == [0.0, 0.0]  # the new episode's
    # The next step steps (no pending reset).
    _, _, _, truncated, infos = envs.step(np.array([8, 8]))
    assert infos["behavior"].tolist() == ["touch-object(0)"] * 2 and not truncated.any()
    envs.close()


def test_send_and_recv_return_the_envs_that_finished():
    envs = VectorEnv(3)
    envs.reset(seed=0)
    envs.send(np.array([8, 8]), env_ids=[0, 2])
    seen: list[int] = []
    while len(seen) < 2:
        obs, rewards, _, _, infos = envs.recv()
        assert obs.shape == (len(infos["env_id"]), 149)
        seen += infos["env_id"].tolist()
    assert sorted(seen) == [0, 2]
    with pytest.raises(InvalidArgumentError, match="no env has been sent"):
        envs.recv()
    envs.send(np.array([13]), env_ids=[1])
    with pytest.raises(InvalidArgumentError, match="in flight"):
        envs.send(np.array([13]), env_ids=[1])
    with pytest.raises(InvalidArgumentError, match="in flight"):
        envs.step(np.array([0, 0, 0]))
    _, _, _, _, infos = envs.recv(min_envs=1)
    assert infos["env_id"].tolist() == [1] and infos["behavior"].tolist() == ["close-gripper"]
    envs.close()


def test_send_and_recv_give_the_lock_step_results():
    a = VectorEnv(2)
    b = VectorEnv(2)
    a.reset(seed=5)
    b.reset(seed=5)
    for act in GRASP:
        lock = a.step(np.array([act, act]))
        b.send(np.array([act, act]))
        got: dict[int, np.ndarray] = {}
        while len(got) < 2:
            obs, rewards, _, _, infos = b.recv()
            for j, i in enumerate(infos["env_id"]):
                got[int(i)] = obs[j]
        assert all(np.array_equal(lock[0][i], got[i]) for i in range(2))
    a.close()
    b.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"num_envs": 0}, "num_envs"),
        ({"num_envs": 300}, "num_envs"),
        ({"object": "anvil"}, "object="),
        ({"num_envs": 2, "object": ["stick"]}, "list of 2"),
        ({"autoreset_mode": AutoresetMode.DISABLED}, "autoreset_mode"),
        ({"obs_mode": "dict"}, "obs_mode"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"detect": "maybe"}, "detect="),
        ({"address": 5}, "address="),
    ],
)
def test_bad_arguments_are_refused_with_a_clear_error(kwargs, match):
    with pytest.raises(InvalidArgumentError, match=match):
        VectorEnv(**kwargs)


def test_bad_actions_seeds_and_ids_are_refused_and_nothing_runs():
    envs = VectorEnv(2)
    with pytest.raises(gymnasium.error.ResetNeeded):
        envs.step(np.array([0, 0]))
    obs, _ = envs.reset(seed=1)
    for bad in ([0], [0, 14], [-1, 0], [0.5, 1.0], "ab"):
        with pytest.raises(InvalidArgumentError, match="actions"):
            envs.step(np.asarray(bad))
    with pytest.raises(InvalidArgumentError, match="env_ids"):
        envs.send(np.array([0]), env_ids=[2])
    with pytest.raises(InvalidArgumentError, match="env_ids"):
        envs.send(np.array([0, 0]), env_ids=[1, 1])
    with pytest.raises(InvalidArgumentError, match="seed"):
        envs.reset(seed=[1])
    with pytest.raises(InvalidArgumentError, match="seed"):
        envs.reset(seed=[1, -2])
    with pytest.raises(InvalidArgumentError, match="options"):
        envs.reset(options={"colour": "red"})
    # Nothing ran: nothing is in flight, and the next step is the one a
    # fresh env takes from the same seeds.
    assert envs._client.in_flight == 0
    after = envs.step(np.array([8, 8]))[0]
    fresh = VectorEnv(2)
    fresh.reset(seed=1)
    assert np.array_equal(fresh.step(np.array([8, 8]))[0], after)
    fresh.close()
    envs.close()
    with pytest.raises(InvalidArgumentError, match="closed"):
        envs.reset()


def test_random_objects_are_drawn_per_env_from_its_seed():
    envs = VectorEnv(4, object="random")
    _, infos = envs.reset(seed=40)
    objects = list(infos["object"])
    _, infos = envs.reset(seed=40)
    envs.close()
    assert list(infos["object"]) == objects
    assert set(objects) <= set(binding_affordances.OBJECTS)
    single = gymnasium.make("BindingAffordances-v0", object="random")
    _, info = single.reset(seed=42)
    single.close()
    assert info["object"] == objects[2]


def test_next_step_autoreset_through_send_and_recv():
    envs = VectorEnv(2, max_episode_steps=1)
    envs.reset(seed=9)
    envs.send(np.array([8, 8]))
    got = 0
    while got < 2:
        _, _, _, truncated, infos = envs.recv()
        assert truncated.all()
        got += len(infos["env_id"])
    # Both are due a reset: send resets them, recv hands out the first
    # observations with reward 0 and no behavior.
    envs.send(np.array([13, 13]))
    obs, rewards, terminated, truncated, infos = envs.recv(min_envs=2)
    assert sorted(infos["env_id"].tolist()) == [0, 1]
    assert rewards.tolist() == [0.0, 0.0] and not truncated.any() and "behavior" not in infos
    assert infos["sim_time"].tolist() == [0.0, 0.0]
    envs.close()


def test_a_failed_env_raises_naming_it_and_the_others_answers_are_kept():
    envs = VectorEnv(2)
    envs.reset(seed=4)
    # The server loses env 0's session.
    envs._client.close_sessions([0], [envs._sessions[0]])
    envs.send(np.array([8, 8]))
    seen: dict[int, np.ndarray] = {}
    with pytest.raises(binding_affordances.SessionNotFoundError) as e:
        while True:
            _, _, _, _, infos = envs.recv()
            for i in infos["env_id"]:
                seen[int(i)] = infos["behavior"]
    assert e.value.env_id == 0 and "env 0" in str(e.value)
    if 1 not in seen:
        _, _, _, _, infos = envs.recv()
        assert infos["env_id"].tolist() == [1]
    # Env 0 is reset on its next send, in a new session.
    envs.send(np.array([8]), env_ids=[0])
    _, rewards, _, _, infos = envs.recv()
    assert infos["env_id"].tolist() == [0] and infos["sim_time"].tolist() == [0.0]
    envs.close()


def test_a_failed_lock_step_raises_and_asks_for_a_reset():
    envs = VectorEnv(2)
    envs.reset(seed=4)
    envs._client.close_sessions([1], [envs._sessions[1]])
    with pytest.raises(binding_affordances.SessionNotFoundError, match="env 1"):
        envs.step(np.array([8, 8]))
    assert envs._client.in_flight == 0
    with pytest.raises(gymnasium.error.ResetNeeded):
        envs.step(np.array([8, 8]))
    obs, _ = envs.reset(seed=4)  # env 1 gets a new session
    expected, _ = single_run(5, ())
    assert np.array_equal(obs[1], expected[0])
    envs.close()


def test_sessions_spread_over_remote_servers_give_the_embedded_worlds(external_server):
    remote = VectorEnv(2, address=[external_server, external_server], token=TOKEN)
    local = VectorEnv(2)
    assert not remote._client.embedded and remote._client.addresses == [external_server] * 2
    r = [remote.reset(seed=21)[0]]
    e = [local.reset(seed=21)[0]]
    for a in GRASP:
        r.append(remote.step(np.array([a, a]))[0])
        e.append(local.step(np.array([a, a]))[0])
    remote.close()
    local.close()
    assert all(data_equivalence(x, y, exact=True) for x, y in zip(r, e))


def test_vector_states_go_on_bit_for_bit_in_another_vector_env():
    a = VectorEnv(2, object=["stick", "mallet"])
    b = VectorEnv(2, object="dumbbell")
    try:
        a.reset(seed=[3, 4])
        a.step(np.array([8, 13]))
        states = a.get_state()
        assert len(states) == 2 and all(s.startswith(b"binding-affordances env state 1\n") for s in states)
        expected = [a.step(np.array(acts)) for acts in ([13, 8], [1, 0], [8, 8])]
        b.reset(seed=9)
        b.step(np.array([0, 0]))
        obs = b.set_state(states)
        assert obs.shape == (2, 149)
        got = [b.step(np.array(acts)) for acts in ([13, 8], [1, 0], [8, 8])]
        for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(expected, got):
            assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
            assert np.array_equal(t1, t2) and np.array_equal(u1, u2)
            assert i1["behavior"].tolist() == i2["behavior"].tolist()
            assert np.array_equal(i1["sim_time"], i2["sim_time"])
            assert list(i1["object"]) == list(i2["object"]) == ["stick", "mallet"]
        with pytest.raises(InvalidArgumentError):
            b.set_state(states[:1])
        with pytest.raises(InvalidArgumentError):
            b.set_state([b"nonsense", states[1]])
    finally:
        a.close()
        b.close()
