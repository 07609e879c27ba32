"""Native vector envs against N single envs (SyncVectorEnv), bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from smc_gym.bilateral.vector_env import Bilateral1DVectorEnv
from smc_gym.contact.vector_env import Contact1DVectorEnv

ENV_ID = "smc_gym/Contact1D-v0"
# Short episodes and a narrow workspace, so a few hundred steps hold several truncations and
# failures (terminations) at different times in different sub-envs.
SHORT = dict(time_limit=0.03, x_limit=0.05)


def assert_same(a, b, path="info"):
    """Equal values, dtypes and keys, recursively; floats compared bit for bit."""
    if isinstance(a, dict):
        assert isinstance(b, dict), path
        assert sorted(a) == sorted(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}[{k!r}]")
        return
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
        return
    if isinstance(a, np.ndarray) and a.dtype == object:
        assert b.dtype == object and a.shape == b.shape, path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
        return
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, \
            f"{path}: {a.dtype}{a.shape} != {getattr(b, 'dtype', type(b))}{np.shape(b)}"
        assert a.tobytes() == b.tobytes(), f"{path}: {a} != {b}"
        return
    assert type(a) is type(b) and a == b, f"{path}: {a!r} != {b!r}"


#: env id, short-episode overrides and native class of each task
TASKS = {
    "contact": (ENV_ID, SHORT, Contact1DVectorEnv),
    "bilateral": ("smc_gym/Bilateral1D-v0", dict(time_limit=0.03, x_limit=0.003),
                  Bilateral1DVectorEnv),
}


def _actions(rng, n, steps, act_dim=1):
    # Out-of-range values exercise clipping and its counter.
    return rng.uniform(-1.5, 1.5, size=(steps, n, act_dim)).astype(np.float32)


@pytest.mark.parametrize("task", list(TASKS))
@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
@pytest.mark.parametrize("scenario", ["randomized", "heldout"])
def test_vector_env_reproduces_sync_vector_env_bit_for_bit(task, mode, scenario):
    env_id, short, cls = TASKS[task]
    n, steps = 5, 150
    native = gym.make_vec(env_id, num_envs=n, scenario=scenario, autoreset_mode=mode, **short)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode(mode)},
                        scenario=scenario, **short)
    assert isinstance(native, cls)
    assert native.metadata["autoreset_mode"] == AutoresetMode(mode)
    assert native.single_observation_space == sync.single_observation_space
    assert native.action_space == sync.action_space
    for out_native, out_sync in zip(native.reset(seed=7), sync.reset(seed=7), strict=True):
        assert_same(out_native, out_sync, "reset")
    n_term = n_trunc = 0
    act_dim = native.single_action_space.shape[0]
    for k, action in enumerate(_actions(np.random.default_rng(0), n, steps, act_dim)):
        got, want = native.step(action), sync.step(action)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), got, want,
                              strict=True):
            assert_same(x, y, f"step {k} {name}")
        n_term += int(got[2].sum())
        n_trunc += int(got[3].sum())
    # the comparison covered several episodes of every kind
    assert n_term >= 3 and n_trunc >= 3


@pytest.mark.parametrize("task", list(TASKS))
def test_disabled_autoreset_with_reset_mask_matches_sync(task):
    env_id, short, _ = TASKS[task]
    n = 4
    native = gym.make_vec(env_id, num_envs=n, scenario="heldout", autoreset_mode="Disabled",
                          **short)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", scenario="heldout",
                        vector_kwargs={"autoreset_mode": AutoresetMode.DISABLED}, **short)
    assert_same(native.reset(seed=[3, 1, 4, 1]), sync.reset(seed=[3, 1, 4, 1]), "reset")
    act_dim = native.single_action_space.shape[0]
    resets = 0
    for action in _actions(np.random.default_rng(1), n, 120, act_dim):
        got, want = native.step(action), sync.step(action)
        assert_same(got, want, "step")
        ended = got[2] | got[3]
        if ended.any():
            resets += 1
            assert_same(native.reset(options={"reset_mask": ended}),
                        sync.reset(options={"reset_mask": ended}), "masked reset")
    assert resets >= 3
    native.step(np.zeros((n, act_dim), np.float32))
    with pytest.raises(ValueError, match="reset_mask"):
        # an ended sub-env that is not reset may not be stepped with autoreset disabled
        for _ in range(60):
            native.step(np.zeros((n, act_dim), np.float32))


@pytest.mark.parametrize("env_id,signal", [("smc_gym/Contact1D-v0", "x"),
                                            ("smc_gym/Bilateral1D-v0", "f_h")])
def test_sub_env_i_is_single_env_seeded_seed_plus_i_over_episodes(env_id, signal):
    n, seed = 3, 11
    vec = gym.make_vec(env_id, num_envs=n, scenario="heldout", time_limit=0.02)
    obs, _ = vec.reset(seed=seed)
    act_dim = vec.single_action_space.shape[0]
    actions = np.random.default_rng(5).uniform(-1, 1, size=(65, n, act_dim)).astype(np.float32)
    traj = [[obs[i].copy()] for i in range(n)]
    sig = [[] for _ in range(n)]
    for a in actions:
        obs, _, _, _, info = vec.step(a)
        for i in range(n):
            traj[i].append(obs[i].copy())
            sig[i].append(info[signal][i])
    for i in range(n):
        env = gym.make(env_id, scenario="heldout", time_limit=0.02)
        o, _ = env.reset(seed=seed + i)
        want, want_sig, done = [o], [], False
        for a in actions[:, i]:
            if done:  # next-step autoreset: the action is ignored, the new episode starts
                o, info = env.reset()
                done = False
            else:
                o, _, term, trunc, info = env.step(a)
                done = term or trunc
            want.append(o)
            want_sig.append(info[signal])
        assert np.array(traj[i]).tobytes() == np.array(want).tobytes()
        assert np.array(sig[i]).tobytes() == np.array(want_sig).tobytes()
    assert len({repr(p) for p in vec.unwrapped.params}) == n  # per-env parameters


def test_seeds_give_identical_runs_and_differ_between_seeds():
    def run(seed):
        vec = Contact1DVectorEnv(num_envs=4, scenario="randomized")
        vec.reset(seed=seed)
        out = [vec.step(np.full((4, 1), 0.3, np.float32))[0] for _ in range(20)]
        return np.array(out)

    assert run(2).tobytes() == run(2).tobytes()
    assert run(2).tobytes() != run(3).tobytes()


def test_bad_input_raises_value_error():
    vec = Contact1DVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="reset"):
        vec.step(np.zeros((2, 1)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"sub-env 1 must be finite.*nan"):
        vec.step(np.array([[0.0], [np.nan]], np.float32))
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros(3))
    with pytest.raises(ValueError, match="num_envs=2"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    with pytest.raises(ValueError, match="num_envs"):
        Contact1DVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        Contact1DVectorEnv(num_envs=1, autoreset_mode="Sometimes")
    with pytest.raises(ValueError, match="scenario"):
        Contact1DVectorEnv(num_envs=1, scenario="nope")


def test_clipping_is_counted_per_sub_env():
    vec = Contact1DVectorEnv(num_envs=2)
    vec.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = vec.step(np.array([[2.0], [0.5]], np.float32))
    assert info["clipped"].tolist() == [True, False]
    assert info["n_clipped"].tolist() == [3, 0]
    assert info["u"].tolist() == [100.0, 50.0]  # clipped to u_max


def test_make_vec_returns_native_env_and_render():
    vec = gym.make_vec(ENV_ID, num_envs=2, render_mode="rgb_array")
    assert isinstance(vec.unwrapped, Contact1DVectorEnv)
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (120, 400, 3)


def test_joined_simulators_step_each_row_as_its_own_simulator_does():
    from smc_gym.kernel import BatchSim

    def sims():
        out = []
        for sc, n in (("randomized-delay", 3), ("nominal", 2)):
            v = gym.make_vec("smc_gym/Contact1D-v0", num_envs=n, scenario=sc)
            v.reset(seed=list(range(n)))
            out.append(v.unwrapped.sim)
        return out

    apart, joined = sims(), BatchSim.concatenate(sims())
    assert joined.max_delay == max(s.max_delay for s in apart)
    rng = np.random.default_rng(1)
    for k in range(60):
        a = rng.uniform(-1, 1, 5)
        rows = 5 if k < 40 else 3  # then only the first simulator's rows
        joined.step(a[:rows], rows)
        apart[0].step(a[:3])
        if k < 40:
            apart[1].step(a[3:])
    for name in ("state", "sig", "obs", "reward", "k"):
        assert getattr(joined, name).tobytes() == np.concatenate(
            [getattr(s, name) for s in apart]).tobytes(), name


def test_joining_simulators_refuses_what_would_change_their_rows():
    from smc_gym.bilateral.sim import BilateralSim
    from smc_gym.contact.sim import ContactSim
    from smc_gym.kernel import BatchSim

    a, b = ContactSim(2, 1e-3, 10, 0), ContactSim(2, 2e-3, 10, 0)
    with pytest.raises(ValueError, match="must share control_dt and n_substeps"):
        BatchSim.concatenate([a, b])
    with pytest.raises(ValueError, match="of one task only"):
        BatchSim.concatenate([a, BilateralSim(2, 1e-3, 10, 0)])
    with pytest.raises(ValueError, match="at least one"):
        BatchSim.concatenate([])
    shallow, deep = ContactSim(1, 1e-3, 10, 0), ContactSim(1, 1e-3, 10, 3)
    shallow.k[:] = 5  # mid-episode: its ring buffer cannot be re-laid
    with pytest.raises(ValueError, match="only right after a reset"):
        BatchSim.concatenate([deep, shallow])
    with pytest.raises(ValueError, match="one action per row"):
        a.step(np.zeros(2), 1)
