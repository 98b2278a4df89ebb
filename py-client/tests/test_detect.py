"""The detection rules of binding (docs/babbler.md) in the env: ``info["i2"]`` and
``info["frame_moved"]``, a grasp-and-lift binding by ``paper`` and by
``follow``, the I2 threshold reaching the reward, and bad arguments."""

from __future__ import annotations

import math

import gymnasium
import pytest

import binding_affordances as ba
from binding_affordances import errors

GRASP_AND_LIFT = (8, 13, 10)  # touch-object(0), close-gripper, lift-arm(+20)


def grasp_and_lift(seed=0, **kwargs):
    env = gymnasium.make("BindingAffordances-v0", object="stick", **kwargs)
    env.reset(seed=seed)
    steps = [env.step(a) for a in GRASP_AND_LIFT]
    env.close()
    return [(reward, info) for _, reward, _, _, info in steps]


def test_the_rules_and_the_default_threshold_are_perceptions():
    assert ba.env.DETECT_RULES == ("paper", "follow")
    assert ba.env.DEFAULT_I2_THRESHOLD == 0.5
    env = ba.BindingAffordancesEnv()
    assert (env.detect, env.i2_threshold) == ("paper", 0.5)
    assert (env._client.detect, env._client.i2_threshold) == ("paper", 0.5)
    env.close()


def test_info_has_i2_and_frame_moved_per_body_frame():
    for _, info in grasp_and_lift():
        assert set(info["i2"]) == {"arm", "wrist"}
        assert set(info["frame_moved"]) == {"arm", "wrist"}
        assert set(info["invariant_cm"]) == {"arm", "wrist"}
        for v in info["i2"].values():
            assert v is None or (isinstance(v, float) and math.isfinite(v) and v >= 0)
        assert all(isinstance(v, bool) for v in info["frame_moved"].values())


@pytest.mark.parametrize("detect", ["paper", "follow"])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_grasp_and_lift_of_the_stick_binds_by_either_rule(detect, seed):
    (r_touch, touch), _, (r_lift, lift) = grasp_and_lift(seed, detect=detect)
    assert r_lift == 1.0 and lift["bound"] and lift["moved"], lift
    # The stick went up with the hand: the wrist frame moved at it and the
    # stick followed it.
    assert lift["frame_moved"]["wrist"], lift
    assert lift["i2"]["wrist"] is not None and lift["i2"]["wrist"] < 0.5, lift
    assert lift["invariant_cm"]["wrist"] < 2.0, lift
    # Touching alone leaves the stick where it was.
    assert r_touch == 0.0 and not touch["bound"] and not touch["moved"], touch


def test_the_i2_threshold_reaches_the_reward():
    # The same world: under `follow` with a threshold below the lift's I2
    # in every frame, nothing binds; `paper` ignores the threshold.
    _, _, (_, lift) = grasp_and_lift(detect="paper")
    defined = [v for v in lift["i2"].values() if v is not None]
    assert defined, lift
    tiny = min(defined) / 2
    if tiny <= 0:
        pytest.skip(f"an I2 of 0 binds under any threshold: {lift['i2']}")
    _, _, (r_strict, strict) = grasp_and_lift(detect="follow", i2_threshold=tiny)
    _, _, (r_paper, paper) = grasp_and_lift(detect="paper", i2_threshold=tiny)
    assert strict["i2"] == lift["i2"] and strict["invariant_cm"] == lift["invariant_cm"]
    assert r_strict == 0.0 and not strict["bound"], strict
    assert r_paper == 1.0 and paper["bound"], paper


@pytest.mark.parametrize("bad", ["x", "Follow", "", None, 1])
def test_an_unknown_detection_rule_is_refused(bad):
    with pytest.raises(errors.InvalidArgumentError, match=r"detect=.*'paper'.*'follow'"):
        ba.BindingAffordancesEnv(detect=bad)
    with pytest.raises(errors.InvalidArgumentError, match=r"detect=.*'paper'.*'follow'"):
        gymnasium.make("BindingAffordances-v0", detect=bad)


@pytest.mark.parametrize("bad", [0, 0.0, -0.5, float("nan"), float("inf"), "0.5", True, None])
def test_a_bad_i2_threshold_is_refused(bad):
    with pytest.raises(errors.InvalidArgumentError, match="i2_threshold=.*finite number greater than 0"):
        ba.BindingAffordancesEnv(i2_threshold=bad)


def test_the_client_checks_its_rule_and_threshold_too():
    with pytest.raises(errors.InvalidArgumentError, match=r'detect="x".*"paper".*"follow"'):
        ba.Client(detect="x")
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(errors.InvalidArgumentError, match="i2_threshold=.*greater than 0"):
            ba.Client(i2_threshold=bad)
    client = ba.Client(detect="follow", i2_threshold=0.25)
    assert (client.detect, client.i2_threshold) == ("follow", 0.25)
    assert "detect=\"follow\"" in repr(client)
    client.close()
