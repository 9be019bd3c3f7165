"""The Gymnasium env: registered, passes the env checker, deterministic per seed, argument checks."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim.env  # noqa: F401  (registers BehaveNav-v0)
from agent.errors import BehavenavError
from sim.env import BehaveNavEnv


@pytest.fixture
def env():
    e = BehaveNavEnv(offices=2, max_steps=5)
    yield e
    e.close()


def test_env_checker_passes(env):
    check_env(env, skip_render_check=True)


def test_registered():
    e = gym.make("BehaveNav-v0", offices=2)
    try:
        obs, info = e.reset(seed=1)
        assert obs.shape == (120, 160, 3) and obs.dtype == np.uint8
    finally:
        e.close()


def test_reset_is_deterministic_per_seed(env):
    obs_a, info_a = env.reset(seed=7)
    obs_b, info_b = env.reset(seed=7)
    assert info_a["pose"] == info_b["pose"] and np.array_equal(obs_a, obs_b)
    _, info_c = env.reset(seed=8)
    assert info_c["pose"] != info_a["pose"] and info_c["seed"] == 8


def test_starts_in_an_office_and_reports_ground_truth(env):
    obs, info = env.reset(seed=2)
    assert info["place_type"] == "office" and info["collided"] is False and len(info["pose"]) == 3
    assert env.observation_space.contains(obs)


def test_step_moves_truncates_and_rewards_zero(env):
    env.reset(seed=3)
    start = env.world.pose()
    flags = []
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
        assert reward == 0.0 and terminated is False and env.observation_space.contains(obs)
        flags.append(truncated)
    assert flags == [False] * 4 + [True]
    assert info["pose"][2] != start[2]          # it turned


def test_gray_observations():
    e = BehaveNavEnv(offices=2, gray=True)
    try:
        obs, _ = e.reset(seed=1)
        assert obs.shape == (120, 160, 1) and e.observation_space.contains(obs)
    finally:
        e.close()


def test_fov_option_changes_the_view():
    views = []
    for fov in (50, 100):
        e = BehaveNavEnv(offices=2, fov_deg=fov)
        views.append(e.reset(seed=4)[0])
        e.close()
    assert not np.array_equal(*views)


@pytest.mark.parametrize("kwargs, word", [({"max_steps": 0}, "max_steps"), ({"fov_deg": -1}, "fov_deg"),
                                          ({"offices": 0}, "offices"), ({"render_mode": "human"}, "render_mode")])
def test_bad_arguments(kwargs, word):
    with pytest.raises(BehavenavError, match=word):
        BehaveNavEnv(**kwargs)


def test_step_before_reset_is_an_error():
    with pytest.raises(BehavenavError, match="reset"):
        BehaveNavEnv(offices=2).step(np.zeros(3, dtype=np.float32))
