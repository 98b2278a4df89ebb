"""User objects from an objects file (``objects=``): listed by the embedded
server after the seven, reachable by name, and a bad file or one given with a
remote address raises InvalidArgumentError naming the field."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from binding_affordances import errors

T_BAR = """
[[object]]
name = "t-bar"
color = [0.9, 0.5, 0.1]
[[object.box]]
size = [30, 2.5, 2.5]
at = [0, 0]
[[object.box]]
size = [2.5, 12.5, 2.5]
at = [13.75, 0]
"""

MY_STICK = """
[[object]]
name = "my-stick"
color = [0.85, 0.15, 0.15]
[[object.box]]
size = [30, 2.5, 2.5]
at = [0, 0]
"""

GRASP_AND_LIFT = (0, 8, 13, 10)  # h0, touch-object(0), close-gripper, lift-arm(+20)


@pytest.fixture
def files(tmp_path):
    a = tmp_path / "t-bar.toml"
    a.write_text(T_BAR)
    b = tmp_path / "my-stick.toml"
    b.write_text(MY_STICK)
    return a, b


def test_user_objects_are_offered_after_the_seven_and_reset_by_name(files):
    env = gymnasium.make("BindingAffordances-v0", object="t-bar", objects=[str(files[0]), files[1]])
    try:
        base = env.unwrapped
        assert base.objects[-2:] == ("t-bar", "my-stick")
        spec = base.spec_from_server["objects"][7]
        assert spec["user_defined"] and spec["corner_count"] == 16
        assert spec["boxes"][1] == {"size_cm": [2.5, 12.5, 2.5], "at_cm": [13.75, 0.0, 0.0]}
        _, info = env.reset(seed=1)
        assert info["object"] == "t-bar"
        _, info = env.reset(seed=1, options={"object": "my-stick"})
        assert info["object"] == "my-stick"
    finally:
        env.close()


def test_a_user_object_built_like_the_stick_grasps_as_the_stick_does(files):
    mine = gymnasium.make("BindingAffordances-v0", object="my-stick", objects=files[1])
    stick = gymnasium.make("BindingAffordances-v0", object="stick")
    try:
        a, _ = mine.reset(seed=4)
        b, _ = stick.reset(seed=4)
        np.testing.assert_array_equal(a, b)
        for action in GRASP_AND_LIFT:
            a, ra, *_ = mine.step(action)
            b, rb, *_ = stick.step(action)
            np.testing.assert_array_equal(a, b)
            assert ra == rb
    finally:
        mine.close()
        stick.close()


def test_a_bad_file_or_objects_with_an_address_raise_invalid_argument(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(T_BAR.replace("at = [13.75, 0]", "at = [20, 0]"))
    with pytest.raises(errors.InvalidArgumentError, match=r'bad\.toml: object "t-bar": box\[2\]'):
        gymnasium.make("BindingAffordances-v0", object="t-bar", objects=bad)
    with pytest.raises(errors.InvalidArgumentError, match="cannot be read"):
        gymnasium.make("BindingAffordances-v0", objects=tmp_path / "missing.toml")
    with pytest.raises(errors.InvalidArgumentError, match="sim-server --objects"):
        gymnasium.make(
            "BindingAffordances-v0", address="http://127.0.0.1:9", objects=bad
        )
    with pytest.raises(errors.InvalidArgumentError, match="list of paths"):
        gymnasium.make("BindingAffordances-v0", objects=3)
