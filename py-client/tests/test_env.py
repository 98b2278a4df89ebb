"""The gymnasium environment: Gymnasium's checker, determinism, the reward of a
grasp-and-lift, the structured observation, episode ends, and errors."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import binding_affordances as ba
from binding_affordances import InvalidArgumentError
from binding_affordances import errors

GRASP_AND_LIFT = (0, 8, 13, 10)  # h0, touch-object(0), close-gripper, lift-arm(+20)


@pytest.fixture
def stick():
    env = gymnasium.make("BindingAffordances-v0", object="stick")
    yield env
    env.close()


def rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(obs)
    return out


@pytest.mark.parametrize(
    "kwargs",
    [
        {"object": "dumbbell", "obs_mode": "flat"},
        {"object": "dumbbell", "obs_mode": "dict"},
        {"object": "spindle", "render_mode": "rgb_array"},
        {"object": "stick", "detect": "follow", "i2_threshold": 0.3},
        {"object": "stick", "action_mode": "parameterized"},
    ],
)
def test_check_env_passes_without_warnings(kwargs):
    env = gymnasium.make("BindingAffordances-v0", **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    env.close()
    assert [str(w.message) for w in caught] == []


def test_parameterized_actions_scale_onto_the_published_ranges():
    env = gymnasium.make("BindingAffordances-v0", object="stick", action_mode="parameterized")
    u = env.unwrapped
    assert u.behavior_text((1, [1.0])) == "rotate-arm(+90.000000)"
    assert u.behavior_text((4, np.array([0.0], dtype=np.float32))) == "touch-object(+0.000000)"
    assert u.behavior_text((5, [-1.0])) == "lift-arm(+0.000000)"
    assert u.behavior_text((8, [0.3])) == "close-gripper"
    env.reset(seed=2)
    # touch-object(0), close-gripper, lift-arm(+20): the grasp, as the discrete actions give it.
    rewards = [env.step(a)[1] for a in [(4, [0.0]), (8, [0.0]), (5, [1 / 3])]]
    assert rewards[-1] == 1.0
    for bad in [(9, [0.0]), (1, [1.5]), (1, [float("nan")]), 3, "b0"]:
        with pytest.raises(InvalidArgumentError, match="action space"):
            env.step(bad)
    env.close()
    with pytest.raises(InvalidArgumentError, match="action_mode"):
        gymnasium.make("BindingAffordances-v0", action_mode="continuous")


def test_make_works_without_importing_the_package_first():
    code = (
        "import gymnasium, sys\n"
        "env = gymnasium.make('binding_affordances:BindingAffordances-v0', object='beam')\n"
        "obs, info = env.reset(seed=3)\n"
        "assert 'binding_affordances' in sys.modules and obs.shape == (149,)\n"
        "assert env.spec.max_episode_steps == 100\n"
        "print(info['object'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "beam"


def test_the_spaces_come_from_the_servers_spec(stick):
    spec = stick.unwrapped.spec_from_server
    assert stick.action_space == gymnasium.spaces.Discrete(14)
    assert stick.observation_space.shape == (149,)
    assert stick.observation_space.dtype == np.float32
    assert np.array_equal(stick.observation_space.low, spec["low"])
    assert np.array_equal(stick.observation_space.high, spec["high"])
    assert np.all(np.isfinite(stick.observation_space.low))
    assert tuple(a["text"] for a in spec["actions"]) == ba.ACTION_TEXTS
    assert tuple(o["name"] for o in spec["objects"]) == ba.OBJECTS
    limits = {b["name"]: b["time_limit_steps"] for b in spec["behaviors"]}
    assert limits["touch-object"] == 2400 and limits["open-gripper"] == 400
    # How the server runs its physics, as it says (for a run's records).
    assert spec["solver"]["engine"].startswith("rapier3d ")
    assert spec["solver"]["iterations"] == 1
    assert spec["solver"]["contact_frequency_hz"] == 60.0
    assert spec["solver"]["table_contact_frequency_hz"] == 30.0
    assert spec["solver"]["allowed_error_m"] == 0.0005
    assert spec["solver"]["prediction_distance_m"] == 0.005
    assert spec["arm"] is not None and spec["arm"]["model"].startswith("stiff")
    assert spec["arm"]["press_bound_n"] == 40.0
    assert spec["arm"]["table_stiffness_n_per_m"] == 1e5
    assert {m["name"] for m in spec["motion_profiles"]} >= {"joint-move", "lift", "contact"}
    assert spec["hand"] is not None and spec["hand"]["start_opening_m"] == 0.04
    pairs = {(m["material"], m["surface"]): m for m in spec["materials"]}
    assert set(pairs) == {("wood", s) for s in ("self", "pad", "fingertip", "arm", "table")}
    for m in spec["materials"]:
        low, high = m["range"]
        assert low < m["coefficient"] < high and m["source"]
    assert pairs[("wood", "self")]["coefficient"] == spec["objects"][0]["friction"]
    assert spec["objects"][0]["material"] == "wood"
    assert "geometric mean" in spec["friction_rule"]
    assert spec["arm"] is not None
    assert 0 < spec["arm"]["touch_force_n"] < spec["arm"]["lower_hold_n"] < spec["arm"]["press_bound_n"]
    assert spec["hand_on_table"] is not None and spec["hand_on_table"]["surface"] == "table"


def test_same_seed_same_observations_and_different_seeds_differ():
    actions = (8, 13, 10, 1, 3, 12)
    a = gymnasium.make("BindingAffordances-v0", object="mallet")
    b = gymnasium.make("BindingAffordances-v0", object="mallet")
    first = rollout(a, 11, actions)
    second = rollout(b, 11, actions)
    other = rollout(b, 12, actions)
    # And a reset in a session that has already run replays too.
    again = rollout(a, 11, actions)
    a.close()
    b.close()
    for x, y, z in zip(first, second, again):
        assert np.array_equal(x, y)
        assert np.array_equal(x, z)
    assert not np.array_equal(first[0], other[0])


def test_reset_without_a_seed_continues_the_seeded_stream():
    env = gymnasium.make("BindingAffordances-v0", object="spindle")
    env.reset(seed=5)
    o1, _ = env.reset()
    env.reset(seed=5)
    o2, _ = env.reset()
    o3, _ = env.reset()
    env.close()
    assert np.array_equal(o1, o2)
    assert not np.array_equal(o2, o3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grasp_and_lift_of_the_stick_binds(stick, seed):
    stick.reset(seed=seed)
    rewards, infos = [], []
    for a in GRASP_AND_LIFT:
        _, r, terminated, truncated, info = stick.step(a)
        rewards.append(r)
        infos.append(info)
        assert not terminated and not truncated
    assert [i["behavior"] for i in infos] == [
        "reset-robot",
        "touch-object(0)",
        "close-gripper",
        "lift-arm(+20)",
    ]
    assert rewards[3] == 1.0
    lift = infos[3]
    assert lift["moved"] and lift["bound"]
    assert set(lift["invariant_cm"]) == {"arm", "wrist"}
    assert min(lift["invariant_cm"].values()) < 2.0
    assert lift["true_state"]["object_position"][2] > 0.1
    assert infos[1]["outcome"] == "touched"
    # Touching alone leaves the stick where it was: no reward.
    assert rewards[1] == 0.0 and not infos[1]["moved"]
    times = [i["sim_time"] for i in infos]
    assert times == sorted(times) and times[0] > 0


def test_a_grasp_presses_the_inner_sensors_in_the_published_order(stick):
    names = stick.unwrapped.spec_from_server["tactile_names"]
    assert names == ["left-inner", "left-outer", "right-inner", "right-outer", "palm"]
    # The spec sheet lists them in the same order.
    assert ", ".join(names) in ba.BindingAffordancesEnv.__doc__
    stick.reset(seed=0)
    for a in (8, 13):  # touch-object(0), close-gripper
        obs, *_ = stick.step(a)
    touch = dict(zip(names, obs[69:74].tolist()))
    assert touch["left-inner"] > 5.0 and touch["right-inner"] > 5.0, touch
    assert touch["left-outer"] < 0.5 and touch["right-outer"] < 0.5, touch


def test_a_behavior_with_any_parameter_in_range(stick):
    stick.reset(seed=4)
    _, _, _, _, info = stick.unwrapped.step_behavior("b0(+12.5)")
    assert info["behavior"] == "rotate-arm(+12.5)"
    assert info["outcome"] == "completed"
    with pytest.raises(errors.InvalidArgumentError, match="outside the valid range"):
        stick.unwrapped.step_behavior("rotate-arm(+400)")
    with pytest.raises(errors.InvalidArgumentError, match="exactly one behavior"):
        stick.unwrapped.step_behavior("h0 b7")


def test_dict_observations_split_the_flat_layout():
    flat = gymnasium.make("BindingAffordances-v0", object="mallet")
    structured = gymnasium.make("BindingAffordances-v0", object="mallet", obs_mode="dict")
    f, _ = flat.reset(seed=9)
    d, _ = structured.reset(seed=9)
    assert structured.observation_space.contains(d)
    assert d["markers"].shape == (23, 3) and d["corners"].shape == (24, 3)
    assert np.array_equal(d["markers"].ravel(), f[0:69])
    assert np.array_equal(d["touch"], f[69:74])
    assert np.array_equal(d["color"], f[74:77])
    assert np.array_equal(d["corners"].ravel(), f[77:149])
    assert d["corner_mask"].sum() == 16 and d["corner_mask"][:16].all()
    assert not f[77 + 16 * 3 :].any()
    flat.close()
    structured.close()


def test_trajectory_on_request():
    env = gymnasium.make("BindingAffordances-v0", object="stick", include_trajectory=True)
    obs, _ = env.reset(seed=1)
    obs2, _, _, _, info = env.step(8)
    traj = info["trajectory"]
    env.close()
    assert traj.dtype == np.float32 and traj.shape[1] == 149 and traj.shape[0] >= 2
    assert np.array_equal(traj[0], obs) and np.array_equal(traj[-1], obs2)


def test_random_object_is_drawn_per_episode():
    env = gymnasium.make("BindingAffordances-v0", object="random")
    seen = set()
    env.reset(seed=0)
    for _ in range(12):
        _, info = env.reset()
        seen.add(info["object"])
    env.close()
    assert len(seen) >= 4 and seen <= set(ba.OBJECTS)


def test_carried_behind_the_robot_and_dropped_terminates(stick):
    stick.reset(seed=2)
    for a in (8, 13, 10):
        _, _, terminated, _, _ = stick.step(a)
        assert not terminated
    u = stick.unwrapped
    u.step_behavior("rotate-arm(+90)")
    u.step_behavior("rotate-arm(+90)")
    _, _, terminated, _, info = stick.step(0)
    assert terminated, info["true_state"]["object_position"]


def test_truncated_by_the_episode_limit():
    env = gymnasium.make("BindingAffordances-v0", object="beam", max_episode_steps=3)
    env.reset(seed=0)
    ends = [env.step(1)[3] for _ in range(3)]
    env.close()
    assert ends == [False, False, True]


def test_placement_option_places_the_object(stick):
    _, info = stick.reset(seed=0, options={"placement": (0.3, 0.05, 0.4)})
    _, _, _, _, info = stick.step(0)
    x, y, _ = info["true_state"]["object_position"]
    assert abs(x - 0.3) < 0.01 and abs(y - 0.05) < 0.01


def test_bad_arguments_raise_the_packages_errors():
    with pytest.raises(errors.InvalidArgumentError, match="stick, spindle"):
        gymnasium.make("BindingAffordances-v0", object="teapot")
    with pytest.raises(errors.InvalidArgumentError, match="obs_mode"):
        ba.BindingAffordancesEnv(obs_mode="pixels")
    with pytest.raises(errors.InvalidArgumentError, match="no scheme: write http://localhost:50051"):
        ba.BindingAffordancesEnv(address="localhost:50051")
    with pytest.raises(errors.InvalidArgumentError, match="URL such as"):
        ba.BindingAffordancesEnv(address="http://:50051")
    with pytest.raises(errors.InvalidArgumentError, match="ca_cert"):
        ba.BindingAffordancesEnv(address="https://localhost:1", ca_cert="/no/such/ca.pem")
    with pytest.raises(errors.InvalidArgumentError, match="plain http"):
        ba.BindingAffordancesEnv(address="http://localhost:1", ca_cert=b"pem")
    with pytest.raises(errors.InvalidArgumentError, match="remote server"):
        ba.BindingAffordancesEnv(token="t")
    with pytest.raises(errors.InvalidArgumentError, match="CA certificate"):
        ba.BindingAffordancesEnv(address="https://localhost:1")
    with pytest.raises(errors.InvalidArgumentError, match="sample_every"):
        ba.BindingAffordancesEnv(sample_every=-1)
    with pytest.raises(errors.ServerConnectionError, match="127.0.0.1:1"):
        ba.BindingAffordancesEnv(address="http://127.0.0.1:1")
    env = ba.BindingAffordancesEnv()
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(1)
    env.reset(seed=0)
    for bad in (14, -1, 2.5, "1"):
        with pytest.raises(errors.InvalidArgumentError, match="0..=13"):
            env.step(bad)
    with pytest.raises(errors.InvalidArgumentError, match="options"):
        env.reset(options={"colour": "red"})
    with pytest.raises(errors.InvalidArgumentError, match="placement"):
        env.reset(options={"placement": (0.3, 0.0)})
    with pytest.raises(errors.InvalidArgumentError, match="placement"):
        env.reset(options={"placement": (5.0, 0.0, 0.0)})
    with pytest.raises(errors.InvalidArgumentError, match="finite"):
        env.reset(options={"placement": (0.3, float("nan"), 0.0)})
    # Every error is the package's, and also the matching built-in.
    assert issubclass(errors.InvalidArgumentError, ValueError)
    assert issubclass(errors.ServerConnectionError, ConnectionError)
    env.close()


def test_reset_opens_a_new_session_when_the_server_lost_it(stick):
    first, _ = stick.reset(seed=8)
    u = stick.unwrapped
    u._client.close_session(u._session)
    with pytest.raises(errors.SessionNotFoundError):
        stick.step(1)
    again, _ = stick.reset(seed=8)
    assert np.array_equal(first, again)
    stick.step(1)


def test_an_env_cannot_be_used_in_a_forked_child(stick):
    stick.reset(seed=0)
    pid = os.fork()
    if pid == 0:  # the child: report through the exit code only
        try:
            stick.step(1)
            os._exit(1)
        except errors.BindingAffordancesError as e:
            os._exit(0 if "forked" in str(e) else 2)
        except BaseException:
            os._exit(3)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    # The parent's env still works.
    stick.step(1)


def test_the_client_refuses_calls_after_close():
    client = ba.Client()
    sid, obs, count, t = client.create_session("stick", 1)
    assert obs.shape == (149,) and count == 8
    client.close_session(sid)
    with pytest.raises(errors.SessionNotFoundError):
        client.step(sid, action=1)
    client.close()
    with pytest.raises(errors.InvalidArgumentError, match="closed"):
        client.create_session("stick", 1)


def _infos_equal(a: dict, b: dict) -> bool:
    return all(
        (np.array_equal(a[k], b[k]) if isinstance(a[k], np.ndarray) else a[k] == b[k]) for k in a
    ) and a.keys() == b.keys()


def test_set_state_goes_on_bit_for_bit_in_another_env():
    taken = ba.BindingAffordancesEnv(object="stick")
    other = ba.BindingAffordancesEnv(object="stick")
    try:
        taken.reset(seed=21)
        for a in (8, 13):
            taken.step(a)
        state = taken.get_state()
        assert state.startswith(b"binding-affordances env state 1\n")
        assert taken.spec_from_server["snapshot_format"].encode() in state
        expected = [taken.step(a) for a in (10, 1, 0, 8)]
        expected_reset = taken.reset()

        # Another env, of another object, with a past of its own.
        other.reset(seed=5, options={"object": "mallet"})
        other.step(8)
        obs = other.set_state(state)
        assert obs.dtype == np.float32
        got = [other.step(a) for a in (10, 1, 0, 8)]
        for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(expected, got):
            assert np.array_equal(o1, o2) and (r1, t1, u1) == (r2, t2, u2)
            assert _infos_equal(i1, i2), (i1, i2)
        # np_random came along: the next placement is the same too.
        again = other.reset()
        assert np.array_equal(again[0], expected_reset[0]) and again[1] == expected_reset[1]
    finally:
        taken.close()
        other.close()


def test_a_state_that_cannot_be_read_is_refused_and_changes_nothing(stick):
    stick.reset(seed=2)
    stick.step(8)
    env = stick.unwrapped
    good = env.get_state()
    before = env.get_state()
    corrupt = bytearray(good)
    corrupt[-40] ^= 0x01
    for bad in (b"", b"not a state", bytes(corrupt), good[: len(good) // 2], "a string"):
        with pytest.raises(InvalidArgumentError):
            env.set_state(bad)
        assert env.get_state() == before
