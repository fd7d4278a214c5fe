"""Bad input raises a Python exception with our message; the interpreter never crashes, and a
refused batch leaves every env as it was."""

import numpy as np
import pytest

import magnets


def test_unknown_env_and_bad_options():
    with pytest.raises(ValueError, match="unknown env 'NoSuchEnv-v0'"):
        magnets.make("NoSuchEnv-v0")
    with pytest.raises(ValueError, match="LunarLander-v3"):
        magnets.make("LunarLander-v3", no_such_option=1)
    with pytest.raises(ValueError, match="takes no options"):
        magnets.make("CartPole-v1", gravity=1.0)
    with pytest.raises(ValueError, match="num_envs"):
        magnets.make_vec("CartPole-v1", 0)


def test_order_errors():
    env = magnets.make("CartPole-v1")
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(0)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, t, u, _ = env.step(0)
        done = t or u
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(0)
    vec = magnets.make_vec("CartPole-v1", 2)
    with pytest.raises(RuntimeError, match="before reset"):
        vec.step(np.array([0, 0]))


def test_discrete_action_errors():
    env = magnets.make("CartPole-v1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside Discrete\(2\)"):
        env.step(2)
    with pytest.raises(ValueError, match=r"outside Discrete\(2\)"):
        env.step(-1)
    with pytest.raises(ValueError, match="integer action"):
        env.step(float("nan"))
    with pytest.raises(ValueError, match="integer action"):
        env.step(0.0)
    with pytest.raises(ValueError, match="integer action"):
        env.step(np.array([0, 1]))
    env.step(np.int64(1))
    env.step(np.array(0))


def test_continuous_action_errors():
    env = magnets.make("Pendulum-v1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan], dtype=np.float32))
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(np.array([0.1, 0.2]))
    with pytest.raises(ValueError, match="could not convert|not finite|shape"):
        env.step("left")


def test_vector_batch_errors_leave_envs_untouched():
    vec = magnets.make_vec("CartPole-v1", 3)
    vec.reset(seed=1)
    before = vec.states.copy()
    with pytest.raises(ValueError, match=r"outside Discrete\(2\)"):
        vec.step(np.array([0, 5, 1]))
    with pytest.raises(ValueError, match=r"shape \(3, 1\)"):
        vec.step(np.zeros((3, 1), dtype=np.int64))
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        vec.step(np.array([0, 1]))
    with pytest.raises(ValueError, match="must be integers"):
        vec.step(np.array([0.0, 1.0, 0.0]))
    np.testing.assert_array_equal(vec.states, before)
    cont = magnets.make_vec("MountainCarContinuous-v0", 2)
    cont.reset(seed=0)
    before = cont.states.copy()
    with pytest.raises(ValueError, match="not finite"):
        cont.step(np.array([[0.5], [np.nan]]))
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        cont.step(np.array([0.5, 0.5]))
    np.testing.assert_array_equal(cont.states, before)


def test_state_errors():
    env = magnets.make("CartPole-v1")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="state has 3 values, expected 4"):
        env.set_state([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="not finite"):
        env.set_state([0.0, np.inf, 0.0, 0.0])
