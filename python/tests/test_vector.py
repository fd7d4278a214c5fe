"""make_vec: the same trajectories as one env per index, same-step autoreset as declared, and
Gymnasium's own SyncVectorEnv (same-step mode) as the independent reference."""

import numpy as np
import gymnasium as gym
import pytest
from gymnasium.vector import AutoresetMode

import magnets
from conftest import CLASSIC


def _actions(space, steps, seed):
    space.seed(seed)
    return [space.sample() for _ in range(steps)]


def _run_singles(env_id, n, seed, actions):
    """n single envs reset with seed + i, autoreset by hand the way same-step mode declares."""
    envs = [magnets.make(env_id) for _ in range(n)]
    obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    out = []
    for batch in actions:
        rows = []
        for i, e in enumerate(envs):
            o, r, t, u, _ = e.step(batch[i])
            final = None
            if t or u:
                final = o
                o, _ = e.reset()
            rows.append((o, r, t, u, final))
        out.append(rows)
    return obs, out


@pytest.mark.parametrize("env_id", magnets.env_ids())
def test_same_trajectories_as_one_env_per_index(env_id):
    n, seed = 3, 11
    steps = 150 if "Lunar" in env_id else 1000
    vec = magnets.make_vec(env_id, n)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    actions = _actions(vec.action_space, steps, 3)
    obs0, singles = _run_singles(env_id, n, seed, actions)
    obs, infos = vec.reset(seed=seed)
    np.testing.assert_array_equal(obs, obs0)
    assert infos == {}
    ended_somewhere = False
    for batch, rows in zip(actions, singles):
        obs, rew, term, trunc, infos = vec.step(batch)
        assert obs.dtype == np.float32 and rew.dtype == np.float64 and term.dtype == np.bool_
        for i, (o, r, t, u, final) in enumerate(rows):
            np.testing.assert_array_equal(obs[i], o)
            assert (rew[i], term[i], trunc[i]) == (r, t, u)
            if final is None:
                assert "_final_obs" not in infos or not infos["_final_obs"][i]
            else:
                ended_somewhere = True
                assert infos["_final_obs"][i] and infos["_final_info"][i]
                np.testing.assert_array_equal(infos["final_obs"][i], final)
    assert ended_somewhere or "Lunar" in env_id


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Acrobot-v1", "Pendulum-v1"])
def test_equals_gymnasium_sync_vector_env_same_step(env_id):
    n, seed = 4, 20
    ours = magnets.make_vec(env_id, n)
    theirs = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync",
                          vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})
    o1, _ = ours.reset(seed=seed)
    o2, _ = theirs.reset(seed=seed)
    np.testing.assert_array_equal(o1, o2)
    for batch in _actions(theirs.action_space, 600, 1):
        a1, a2 = ours.step(batch), theirs.step(batch)
        for x, y in zip(a1[:4], a2[:4]):
            np.testing.assert_array_equal(x, y)
        i1, i2 = a1[4], a2[4]
        assert ("final_obs" in i1) == ("final_obs" in i2)
        if "final_obs" in i2:
            np.testing.assert_array_equal(i1["_final_obs"], i2["_final_obs"])
            for i in np.flatnonzero(i2["_final_obs"]):
                np.testing.assert_array_equal(i1["final_obs"][i], i2["final_obs"][i])


def test_thread_counts_give_identical_results():
    runs = []
    for threads in (1, 2, None):
        vec = magnets.make_vec("LunarLander-v3", 16, num_threads=threads)
        obs, _ = vec.reset(seed=3)
        trace = [obs]
        for batch in _actions(vec.action_space, 120, 9):
            trace.extend(vec.step(batch)[:4])
        runs.append(trace)
    for other in runs[1:]:
        for x, y in zip(runs[0], other):
            np.testing.assert_array_equal(x, y)


def test_reset_with_seed_list_and_none():
    vec = magnets.make_vec("CartPole-v1", 3)
    obs, _ = vec.reset(seed=[5, None, 7])
    np.testing.assert_array_equal(obs[0], magnets.make("CartPole-v1").reset(seed=5)[0])
    np.testing.assert_array_equal(obs[2], magnets.make("CartPole-v1").reset(seed=7)[0])
    with pytest.raises(ValueError, match="2 seeds for 3 envs"):
        vec.reset(seed=[1, 2])


def test_returned_arrays_are_fresh():
    vec = magnets.make_vec("CartPole-v1", 2)
    o1, _ = vec.reset(seed=0)
    kept = o1.copy()
    o2 = vec.step(np.array([0, 1]))[0]
    assert o1 is not o2
    np.testing.assert_array_equal(o1, kept)


def test_continuous_actions_any_float_dtype():
    vec = magnets.make_vec("Pendulum-v1", 2)
    vec.reset(seed=0)
    a32 = vec.step(np.array([[0.5], [-0.5]], dtype=np.float32))
    vec.reset(seed=0)
    a64 = vec.step([[0.5], [-0.5]])
    np.testing.assert_array_equal(a32[0], a64[0])


def test_safety_costs_in_infos_equal_one_env_per_index():
    n, steps = 3, 40
    vec = magnets.make_vec("SafetyPointGoal1-v0", n)
    assert vec.has_costs
    singles = [magnets.make("SafetyPointGoal1-v0") for _ in range(n)]
    vec.reset(seed=11)
    for i, e in enumerate(singles):
        e.reset(seed=11 + i)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        actions = rng.uniform(-1, 1, size=(n, 2)).astype(np.float32)
        _, _, _, _, infos = vec.step(actions)
        want = [e.step(actions[i])[4]["cost"] for i, e in enumerate(singles)]
        assert infos["cost"].dtype == np.float64
        assert infos["_cost"].all()
        assert list(infos["cost"]) == want
    plain = magnets.make_vec("CartPole-v1", 2)
    plain.reset(seed=0)
    assert "cost" not in plain.step(np.zeros(2, dtype=np.int64))[4]
