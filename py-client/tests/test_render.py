"""Rendering through the env: rgb_array frames of the right shape that show the
object in its colour and change when the arm moves; bad render arguments;
RecordVideo writing a movie. (Gymnasium's checker with the render mode
declared is in test_env.py.)"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import binding_affordances
from binding_affordances import errors


def test_rgb_array_frames_show_the_object_and_follow_the_arm():
    env = gymnasium.make(
        "BindingAffordances-v0", object="stick", render_mode="rgb_array", render_camera="overhead"
    )
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    # The stick is red (its published colour): some pixels are clearly red.
    r, g, b = (first[..., i].astype(int) for i in range(3))
    assert ((r > g + 60) & (r > b + 60)).sum() > 50
    env.step(1)  # rotate-arm(+20)
    moved = env.render()
    env.close()
    assert (np.abs(moved.astype(int) - first.astype(int)).sum(axis=2) > 30).sum() > 500


def test_bad_render_arguments_are_refused():
    with pytest.raises(errors.InvalidArgumentError, match="render_mode"):
        binding_affordances.BindingAffordancesEnv(render_mode="human")
    with pytest.raises(errors.InvalidArgumentError, match="render_camera"):
        gymnasium.make("BindingAffordances-v0", render_mode="rgb_array", render_camera="side")
    with pytest.raises(errors.InvalidArgumentError, match="render_size"):
        gymnasium.make("BindingAffordances-v0", render_mode="rgb_array", render_size=(8, 8))


def test_record_video_writes_a_movie(tmp_path):
    pytest.importorskip("moviepy", reason="the [video] extra is not installed")
    env = gymnasium.make("BindingAffordances-v0", object="dumbbell", render_mode="rgb_array")
    videos = tmp_path / "videos"
    env = gymnasium.wrappers.RecordVideo(env, str(videos), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=1)
    for a in (8, 13, 10, 1):
        env.step(a)
    env.close()
    movies = list(videos.glob("*.mp4"))
    assert movies and movies[0].stat().st_size > 1000
