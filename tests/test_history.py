"""Observation history: the documented layout, restarts at episode starts in the single env,
the vector env (both autoreset modes) and the evaluation controller, all equal."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from smc_gym.config import ConfigError
from smc_gym.history import History, ObsHistory, VectorObsHistory, check_history

ID = "smc_gym/Contact1D-v0"


def test_the_layout_is_observations_newest_first_then_actions():
    h = History(1, 2, 1, 2)
    h.start(np.array([[1.0, 1.0]]))
    assert h.observation().tolist() == [[1, 1, 1, 1, 1, 1, 0, 0]]
    h.push(np.array([0.5]), np.array([[2.0, 2.0]]))
    h.push(np.array([7.0]), np.array([[3.0, 3.0]]))  # actions are clipped as the env applies
    assert h.observation().tolist() == [[3, 3, 2, 2, 1, 1, 1, 0.5]]


def test_the_single_env_wrapper_restarts_at_reset():
    env = ObsHistory(gym.make(ID, time_limit=0.01), 3)
    obs, _ = env.reset(seed=0)
    d = gym.make(ID).observation_space.shape[0]
    assert obs.shape == (4 * d + 3,) and env.observation_space.contains(obs)
    assert (obs[:d] == obs[d:2 * d]).all() and (obs[-3:] == 0).all()
    obs, *_ = env.step(np.array([0.25], np.float32))
    assert obs[-3] == np.float32(0.25) and (obs[-2:] == 0).all()
    obs, _ = env.reset(seed=1)
    assert (obs[-3:] == 0).all()


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_the_vector_wrapper_equals_single_wrappers_across_autoresets(mode):
    n, steps, k = 3, 40, 2
    rng = np.random.default_rng(1)
    acts = rng.uniform(-1, 1, (steps, n, 1)).astype(np.float32)
    venv = VectorObsHistory(gym.make_vec(ID, num_envs=n, scenario="randomized",
                                         autoreset_mode=mode, time_limit=0.015), k)
    obs, _ = venv.reset(seed=5)
    got, finals = [obs], []
    for t in range(steps):
        obs, _, term, trunc, info = venv.step(acts[t])
        got.append(obs)
        finals.append(info.get("final_obs"))
    for i in range(n):
        env = ObsHistory(gym.make(ID, scenario="randomized", time_limit=0.015), k)
        o, _ = env.reset(seed=5 + i)
        assert (o == got[0][i]).all()
        restart = False
        for t in range(steps):
            if restart:
                o, _ = env.reset()
                assert (o == got[t + 1][i]).all()
                restart = False
                continue
            o, _, term, trunc, _ = env.step(acts[t, i])
            if term or trunc:
                if mode == "SameStep":
                    assert (finals[t][i] == o).all()
                    o, _ = env.reset()
                else:
                    restart = True
            assert (o == got[t + 1][i]).all(), (i, t)


def test_the_evaluation_controller_rebuilds_the_training_observation():
    from smc_gym.agents.learning.policy import PolicyController

    seen = []

    class Model:
        action_space = gym.spaces.Box(-1, 1, (1,))

        def predict(self, o, deterministic):
            seen.append(o.copy())
            return np.full((o.shape[0], 1), 0.3), None

    pc = PolicyController(Model(), None, "contact", 2, history=2)
    env = VectorObsHistory(gym.make_vec(ID, num_envs=2, time_limit=0.01), 2)
    want, _ = env.reset(seed=0)
    raw = env.env
    o = raw.reset(seed=0)[0]
    pc.reset()
    for _ in range(4):
        a = pc.act(o)
        assert (seen[-1] == want).all()
        o, *_ = raw.step(a.astype(np.float32))
        want, *_ = _push(env, a, o)
    pc.reset(np.array([True, False]))
    pc.act(o)
    assert (seen[-1][0, -2:] == 0).all() and (seen[-1][1, -2:] != 0).all()


def _push(wrapper, a, o):
    wrapper.history.push(a, o)
    return (wrapper.history.observation(),)


@pytest.mark.parametrize("k", [-1, 33, 1.5, True])
def test_bad_history_lengths_are_one_line_errors(k):
    with pytest.raises(ConfigError, match="history must be an integer"):
        check_history(k)
