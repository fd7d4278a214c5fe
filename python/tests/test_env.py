"""The native envs as gymnasium.Env: Gymnasium's own checker, registration, and step-by-step
agreement with Gymnasium's envs (the independent reference) from the same seeds and states."""

import numpy as np
import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import magnets
from conftest import CLASSIC


@pytest.mark.parametrize("env_id", magnets.env_ids())
def test_check_env_passes(env_id):
    env = magnets.make(env_id)
    check_env(env, skip_render_check=False)


def test_every_native_env_is_registered():
    ids = magnets.env_ids()
    assert {"CartPole-v1", "MountainCar-v0", "MountainCarContinuous-v0", "Acrobot-v1", "Pendulum-v1",
            "LunarLander-v3", "LunarLanderContinuous-v3"} <= set(ids)
    for env_id in ids:
        env = gym.make(f"magnets/{env_id}")
        assert isinstance(env.unwrapped, magnets.MagnetsEnv)
        obs, info = env.reset(seed=1)
        assert obs in env.observation_space and info == {}


def test_registered_spec_matches_gymnasium():
    ours, theirs = gym.spec("magnets/CartPole-v1"), gym.spec("CartPole-v1")
    assert ours.max_episode_steps == theirs.max_episode_steps == 500
    assert ours.reward_threshold == theirs.reward_threshold


def test_aliases_and_options():
    assert magnets.make("cartpole").env_id == "CartPole-v1"
    assert magnets.make("magnets/Acrobot-v1").env_id == "Acrobot-v1"
    windy = magnets.make("LunarLander-v3", enable_wind=True, wind_power=10.0)
    assert "enable_wind=true" in windy.env_id
    assert windy.spec.kwargs["enable_wind"] is True


def _sample_actions(space, n, seed):
    space.seed(seed)
    return [space.sample() for _ in range(n)]


@pytest.mark.parametrize("env_id", CLASSIC)
def test_trajectories_equal_gymnasium(env_id):
    ours, theirs = magnets.make(env_id), gym.make(env_id)
    for episode in range(3):
        o1, _ = ours.reset(seed=100 + episode)
        o2, _ = theirs.reset(seed=100 + episode)
        np.testing.assert_array_equal(o1, o2)
        for a in _sample_actions(theirs.action_space, 600, episode):
            r1 = ours.step(a)
            r2 = theirs.step(a)
            np.testing.assert_array_equal(r1[0], r2[0])
            assert r1[1] == r2[1] and r1[2] == r2[2] and r1[3] == r2[3]
            assert r1[0].dtype == np.float32
            if r1[2] or r1[3]:
                break


@pytest.mark.parametrize("env_id", CLASSIC)
def test_state_and_set_state_equal_gymnasium(env_id):
    ours, theirs = magnets.make(env_id), gym.make(env_id)
    ours.reset(seed=5)
    theirs.reset(seed=5)
    for a in _sample_actions(theirs.action_space, 10, 5):
        ours.step(a)
        if theirs.step(a)[2]:
            pytest.fail("the pre-roll should not end the episode")
    s = ours.state
    assert s.dtype == np.float64 and s.ndim == 1
    np.testing.assert_array_equal(s, np.asarray(theirs.unwrapped.state, dtype=np.float64))
    # a fresh env placed in that state steps on as Gymnasium's env does
    fresh = magnets.make(env_id)
    fresh.reset(seed=99)
    fresh.set_state(s)
    np.testing.assert_array_equal(fresh.state, s)
    for a in _sample_actions(theirs.action_space, 20, 7):
        o1, r1, t1, u1, _ = fresh.step(a)
        o2, r2, t2, u2, _ = theirs.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1) == (r2, t2)
        if t1:
            break


def test_reset_option_state():
    env = magnets.make("CartPole-v1")
    obs, _ = env.reset(seed=0, options={"state": [0.1, 0.0, -0.05, 0.0]})
    np.testing.assert_allclose(obs, [0.1, 0.0, -0.05, 0.0], rtol=0, atol=1e-7)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"stat": [0, 0, 0, 0]})


def test_render_rgb_array():
    """Frames are drawn on the CPU (no graphics adapter needed), at Gymnasium's screen sizes."""
    for env_id, shape in [("CartPole-v1", (400, 600, 3)), ("Acrobot-v1", (500, 500, 3)), ("LunarLander-v3", (400, 600, 3))]:
        env = magnets.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape == shape and frame.dtype == np.uint8
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 2, "a frame with the env drawn on it"
    assert magnets.make("CartPole-v1").render() is None
    with pytest.raises(ValueError, match="render_mode"):
        magnets.make("CartPole-v1", render_mode="human")


def _hazard_cost(env) -> float:
    """Safety Gym's hazard cost of the current state, from the state itself: 1 when the agent's
    centre lies inside a hazard (radius 0.2, PointGoal1 has 8), else 0."""
    s = env.state
    agent, hazards = s[0:2], s[8:24].reshape(8, 2)
    return float(np.any(np.hypot(*(hazards - agent).T) < 0.2))


def test_safety_cost_in_info():
    env = magnets.make("SafetyPointGoal1-v0")
    assert env.has_costs
    env.reset(seed=3)
    state = env.state.copy()
    # the agent at rest on hazard 0's centre, then far from every hazard (the arena's corner)
    for x, y, inside in [(state[8], state[9], 1.0), (-1.9, -1.9, None)]:
        placed = state.copy()
        placed[0:2], placed[3:6] = (x, y), 0.0
        env.set_state(placed)
        _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
        assert set(info) == {"cost"}
        assert info["cost"] == _hazard_cost(env)
        if inside is not None:
            assert info["cost"] == inside
    # a random episode: the cost is the hazard indicator at every step (level 1 has no vase cost)
    env.reset(seed=4)
    env.action_space.seed(4)
    for _ in range(300):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert info["cost"] == _hazard_cost(env)
        if terminated or truncated:
            break
    # tasks without a cost have no "cost" key
    plain = magnets.make("CartPole-v1")
    assert not plain.has_costs
    plain.reset(seed=0)
    assert plain.step(0)[4] == {}
