"""The conventions of Gymnasium, PettingZoo and Python that RL libraries rely on, one test each:
the wording of an unexpected keyword, the fixed flat ``info`` keys, PettingZoo's ``env()`` and
``parallel_env()``, ``render_mode="human"``, the ``VectorEnv`` attribute API and one documented
autoreset mode."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers.vector import DictInfoToList

import smc_gym  # noqa: F401  (registers the envs)
from smc_gym.config import ConfigError

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "train"
C, B = "smc_gym/Contact1D-v0", "smc_gym/Bilateral1D-v0"
CR, BR = "smc_gym/Contact1DResidual-v0", "smc_gym/Bilateral1DResidual-v0"
#: short episodes and a narrow workspace: a few hundred steps end several episodes of each kind
SHORT = {C: {"time_limit": 0.03, "x_limit": 0.05}, B: {"time_limit": 0.03, "x_limit": 0.003}}
# the hybrids with full authority, so that random residuals can still drive the mass out
SHORT[CR], SHORT[BR] = {**SHORT[C], "authority": 2.0}, {**SHORT[B], "authority": 2.0}


def _pz(kind):
    from smc_gym.pz import bilateral_v0

    return getattr(bilateral_v0, kind)


def _team(**kw):
    from smc_gym.agents.learning.team import TeamVectorEnv

    return TeamVectorEnv(2, **kw)


# --- 1. an unknown keyword is Python's TypeError ----------------------------------------------

CONSTRUCTORS = {
    "gym.make contact": lambda **kw: gym.make(C, **kw),
    "gym.make bilateral": lambda **kw: gym.make(B, **kw),
    "gym.make contact residual": lambda **kw: gym.make(CR, **kw),
    "gym.make bilateral residual": lambda **kw: gym.make(BR, **kw),
    "gym.make_vec contact": lambda **kw: gym.make_vec(C, num_envs=2, **kw),
    "gym.make_vec bilateral": lambda **kw: gym.make_vec(B, num_envs=2, **kw),
    "gym.make_vec contact residual": lambda **kw: gym.make_vec(CR, num_envs=2, **kw),
    "gym.make_vec bilateral residual": lambda **kw: gym.make_vec(BR, num_envs=2, **kw),
    "pettingzoo env": lambda **kw: _pz("env")(**kw),
    "pettingzoo parallel_env": lambda **kw: _pz("parallel_env")(**kw),
    "team vector env": _team,
}


@pytest.mark.parametrize("make", list(CONSTRUCTORS.values()), ids=list(CONSTRUCTORS))
def test_unknown_keyword_is_a_type_error_worded_as_pythons_own(make):
    def python_own(*, scenario=None):
        return scenario

    with pytest.raises(TypeError) as own:
        python_own(foo=1)
    with pytest.raises(TypeError) as ours:
        make(foo=1)
    message = str(ours.value)
    # the pattern a library that drops a refused optional keyword matches, on Python's own text
    pattern = r"^[\w.<>]+\(\) got an unexpected keyword argument '(\w+)'"
    assert re.match(pattern, str(own.value)).group(1) == "foo"
    assert re.match(pattern, message).group(1) == "foo", message
    assert "\n" not in message and "; accepted: " in message and "scenario" in message
    with pytest.raises(TypeError, match=r"argument 'scenaro' \(did you mean 'scenario'\?\); "
                                        r"accepted: "):
        make(scenaro="nominal")


# --- 2. info: the same flat keys at every step and at reset --------------------------------------

def _record_dtype(info):
    return np.dtype([(k, np.asarray(v).dtype, np.shape(v)) for k, v in info.items()])


@pytest.mark.parametrize("env_id", [C, B, CR, BR])
def test_info_has_the_same_flat_numeric_keys_at_reset_and_every_step(env_id):
    env = gym.make(env_id, scenario="heldout", **SHORT[env_id])
    base = env.unwrapped
    _, info = env.reset(seed=3)
    assert info["clipped"] is False and info["n_clipped"] == 0 and info["failure"] == 0
    assert all(info[k] == 0.0 for k in info if k.startswith("reward_"))
    # a replay buffer with one typed column per key: a string, a dict or a missing or extra key
    # in any info would not fit
    dtype = _record_dtype(info)
    rows = np.zeros(400, dtype=dtype)
    rows[0] = tuple(info.values())
    keys = list(info)
    rng = np.random.default_rng(0)
    codes = set()
    for j in range(1, len(rows)):
        action = rng.uniform(-1.5, 1.5, env.action_space.shape).astype(np.float32)
        _, _, terminated, truncated, info = env.step(action)
        assert list(info) == keys, f"step {j}: keys {list(info)} != {keys}"
        assert _record_dtype(info) == dtype, f"step {j}"
        rows[j] = tuple(info.values())
        assert (info["failure"] != 0) == terminated
        if terminated:
            codes.add(base.failures[info["failure"]])
        if terminated or truncated:
            _, info = env.reset()
            assert list(info) == keys and info["failure"] == 0 and info["n_clipped"] == 0
    assert codes and "" not in codes  # failures happened, each named
    assert base.failures[0] == "" and base.scenario.name == "heldout"
    assert base.params is not None and base.nominal is not None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if env_id in (C, B):
            check_env(gym.make(env_id).unwrapped)  # every render mode too, by its spec
        else:  # the hybrid is a wrapper; its render modes are the task env's
            warnings.filterwarnings("ignore", ".*different from the unwrapped version")
            check_env(gym.make(env_id, disable_env_checker=True).env, skip_render_check=True)


@pytest.mark.parametrize("env_id", [C, B, CR, BR])
@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_vector_info_has_the_single_env_keys_every_step(env_id, mode):
    n = 3
    single_keys = set(gym.make(env_id).reset(seed=0)[1])

    def make():
        return gym.make_vec(env_id, num_envs=n, scenario="heldout", autoreset_mode=mode,
                            **SHORT[env_id])

    raw, venv = make(), DictInfoToList(make())  # the same run, as one dict and as a list
    raw_info = raw.reset(seed=5)[1]
    _, infos = venv.reset(seed=5)
    assert [set(i) for i in infos] == [single_keys] * n
    assert all(raw_info[f"_{k}"].all() for k in single_keys)
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(150):
        actions = rng.uniform(-1, 1, venv.action_space.shape).astype(np.float32)
        _, _, terminated, truncated, infos = venv.step(actions)
        raw_info = raw.step(actions)[-1]
        done = terminated | truncated
        # every sub-env reports every key, as an array of one value per sub-env
        assert all(raw_info[f"_{k}"].all() and raw_info[k].shape[0] == n for k in single_keys)
        # as SyncVectorEnv, final_obs and final_info are there on the steps a sub-env ended
        assert ("final_obs" in raw_info) == ("final_info" in raw_info) == \
            (mode == "SameStep" and bool(done.any()))
        for i, info in enumerate(infos):
            extra = {"final_obs", "final_info"} if mode == "SameStep" and done[i] else set()
            assert set(info) == single_keys | extra
            if extra:  # the ended episode's own last info, failure code included
                assert set(info["final_info"]) == single_keys
                assert (info["final_info"]["failure"] != 0) == terminated[i]
            elif mode == "NextStep":
                assert (info["failure"] != 0) == terminated[i]
        ended += int(done.sum())
    assert ended >= 3


# --- 3. PettingZoo: env() is the AEC env, parallel_env() the parallel one ------------------------

def test_pettingzoo_env_is_aec_parallel_env_is_parallel_and_both_pass_pettingzoo_tests():
    pettingzoo = pytest.importorskip("pettingzoo")
    from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, seed_test
    from pettingzoo.utils.wrappers import OrderEnforcingWrapper

    from smc_gym.pz import PZ_ENV_ID, bilateral_v0

    aec = bilateral_v0.env(scenario="heldout")
    assert isinstance(aec, pettingzoo.AECEnv) and isinstance(aec, OrderEnforcingWrapper)
    assert isinstance(aec.unwrapped, bilateral_v0.BilateralParallelEnv)
    assert isinstance(bilateral_v0.parallel_env(), pettingzoo.ParallelEnv)
    assert isinstance(pettingzoo.make("aec", PZ_ENV_ID), pettingzoo.AECEnv)
    assert isinstance(pettingzoo.make("parallel", PZ_ENV_ID), bilateral_v0.BilateralParallelEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # PettingZoo's advice on agent names ("player_0"): the paper's names stay
        warnings.filterwarnings("ignore", "We recommend agents to be named")
        api_test(aec, num_cycles=1000)
        parallel_api_test(bilateral_v0.parallel_env(scenario="heldout"), num_cycles=1000)
        seed_test(bilateral_v0.env)
        max_cycles_test(bilateral_v0)
    # a cycle of the AEC env (master, then slave) is one step of the Gym env
    aec = bilateral_v0.env(scenario="randomized", max_cycles=7)
    aec.reset(seed=4)
    genv = gym.make(B, scenario="randomized").unwrapped
    genv.reset(seed=4)
    cycles = 0
    for agent in aec.agent_iter():
        _, _, term, trunc, _ = aec.last()
        if term or trunc:
            aec.step(None)
            continue
        aec.step(np.full(1, 0.2, np.float32))
        if agent == "slave":
            ginfo = genv.step(np.full(2, 0.2, np.float32))[-1]
            assert aec.infos["master"] == aec.infos["slave"] == ginfo
            cycles += 1
    assert cycles == 7


# --- 4. render_mode="human" ----------------------------------------------------------------------

@pytest.mark.parametrize("make", [lambda: gym.make(C, render_mode="human"),
                                  lambda: gym.make(BR, render_mode="human"),
                                  lambda: _pz("parallel_env")(render_mode="human")],
                         ids=["contact", "bilateral residual", "pettingzoo"])
def test_human_render_mode_draws_during_reset_and_step_and_close_closes(make, monkeypatch):
    matplotlib.use("Agg")  # a machine without a display
    import matplotlib.pyplot as plt

    env = make()
    base = env.unwrapped.gym_env if hasattr(env.unwrapped, "gym_env") else env.unwrapped
    assert "human" in base.metadata["render_modes"] and base.metadata["render_fps"] > 0
    assert "human" in env.metadata["render_modes"]
    frames = []
    draw = type(base).render

    def counting_render(self):
        frames.append(int(self.sim.k[0]))
        return draw(self)

    monkeypatch.setattr(type(base), "render", counting_render)
    env.reset(seed=0)
    assert frames == [0] and base.window is not None
    assert base.window.canvas.required_interactive_framework is None  # Agg: drawn, not shown
    per_frame = round(1 / (base.metadata["render_fps"] * base.params.control_dt))
    for _ in range(3 * per_frame):
        if hasattr(env, "possible_agents"):
            env.step({a: np.full(1, 0.3, np.float32) for a in env.agents})
        else:
            env.step(np.full(env.action_space.shape, 0.3, np.float32))
    assert frames == [0, per_frame, 2 * per_frame, 3 * per_frame]
    # what the figure holds is the frame of the current state, pixel for pixel
    drawn = np.asarray(base.window.canvas.buffer_rgba())[..., :3]
    assert np.array_equal(drawn, base.render_frame(base.sim.sig[0], base.params))
    assert env.render() is None
    number = base.window.number
    env.close()
    assert base.window is None and not plt.fignum_exists(number)


# --- 5. the VectorEnv API: get_attr, set_attr, call ---------------------------------------------

@pytest.mark.parametrize("env_id", [C, B])
def test_native_vector_env_answers_get_attr_set_attr_and_call_as_sync_vector_env(env_id):
    n = 3
    native = gym.make_vec(env_id, num_envs=n, scenario="randomized", render_mode="rgb_array")
    sync = gym.make_vec(env_id, num_envs=n, scenario="randomized", render_mode="rgb_array",
                        vectorization_mode="sync")
    native.reset(seed=9)
    sync.reset(seed=9)
    for name in ("params", "scenario", "nominal", "np_random_seed", "render_mode", "failures",
                 "observation_space", "action_space", "metadata", "info_keys"):
        got, want = native.get_attr(name), sync.get_attr(name)
        assert isinstance(got, tuple) and len(got) == n and got == want, name
    assert [g.bit_generator.state for g in native.get_attr("np_random")] == \
        [g.bit_generator.state for g in sync.get_attr("np_random")]
    for a, b in zip(native.call("render"), sync.call("render"), strict=True):
        assert np.array_equal(a, b)
    # set_attr: one value per sub-env, or one value for all; a new name becomes an attribute
    native.set_attr("tag", ["a", "b", "c"])
    sync.set_attr("tag", ["a", "b", "c"])
    assert native.get_attr("tag") == sync.get_attr("tag") == ("a", "b", "c")
    native.set_attr("tag", "z")
    assert native.get_attr("tag") == ("z",) * n
    gens = [np.random.default_rng(100 + i) for i in range(n)]
    native.set_attr("np_random", gens)
    sync.set_attr("np_random", [np.random.default_rng(100 + i) for i in range(n)])
    assert native.get_attr("np_random_seed") == sync.get_attr("np_random_seed")
    o1, _ = native.reset()
    o2, _ = sync.reset()
    assert o1.tobytes() == o2.tobytes()  # the given generators drew the new episodes
    assert native.get_attr("params") == sync.get_attr("params")
    for env in (native, sync):
        with pytest.raises(ValueError, match="values"):
            env.set_attr("tag", ["a", "b"])
        with pytest.raises(AttributeError, match="no_such_attribute"):
            env.get_attr("no_such_attribute")
    with pytest.raises(AttributeError, match="'params' .*cannot be set"):
        native.set_attr("params", native.get_attr("params"))


def test_hybrid_vector_envs_answer_get_attr_per_sub_env_and_row():
    from smc_gym.agents.learning.residual import ResidualVectorEnv

    res = ResidualVectorEnv("contact", 3, "randomized")
    res.reset(seed=2)
    assert res.get_attr("params") == tuple(res.venv.unwrapped.params)
    assert res.get_attr("observation_space") == (res.single_observation_space,) * 3
    assert res.get_attr("authority") == (0.2,) * 3
    team = _team(scenario="randomized", mode="shared")  # rows: master 0, 1; slave 0, 1
    team.reset(seed=2)
    params = tuple(team.venv.unwrapped.params)
    assert team.get_attr("params") == params + params
    assert team.get_attr("agent") == ("master", "master", "slave", "slave")
    gens = [np.random.default_rng(i) for i in range(2)]
    team.set_attr("np_random", gens + gens)  # the two rows of a sub-env share its generator
    assert team.venv.unwrapped.np_random == tuple(gens)
    with pytest.raises(ValueError, match="share its np_random"):
        team.set_attr("np_random", [np.random.default_rng(i) for i in range(4)])


# --- 6. one documented autoreset mode: NextStep by default, SameStep on request -----------------

def _vector_envs(**kw):
    from smc_gym.agents.learning.residual import ResidualVectorEnv

    return {"contact": lambda: gym.make_vec(C, num_envs=2, **kw),
            "bilateral": lambda: gym.make_vec(B, num_envs=2, **kw),
            "contact residual": lambda: gym.make_vec(CR, num_envs=2, **kw),
            "bilateral residual": lambda: ResidualVectorEnv("bilateral", 2, **kw),
            "team": lambda: _team(**kw)}


@pytest.mark.parametrize("which", list(_vector_envs()))
def test_every_vector_env_defaults_to_next_step_and_offers_same_step(which):
    default = _vector_envs()[which]()
    assert default.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    same = _vector_envs(autoreset_mode="SameStep")[which]()
    assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    doc = type(default.unwrapped).__doc__
    assert '"NextStep"' in doc and '"SameStep"' in doc  # the mode is documented


@pytest.mark.parametrize("task,env_id,side", [("contact", CR, "both"),
                                              ("bilateral", BR, "slave")])
def test_hybrid_next_step_autoreset_reproduces_single_envs_with_gymnasiums_loop(task, env_id,
                                                                                 side):
    from smc_gym.agents.learning.residual import ResidualVectorEnv

    n, seed, steps = 2, 21, 120
    short = {"time_limit": 0.02}
    venv = ResidualVectorEnv(task, n, "heldout", side=side, **short)
    obs, _ = venv.reset(seed=seed)
    actions = np.random.default_rng(3).uniform(
        -1, 1, (steps, n, *venv.single_action_space.shape)).astype(np.float32)
    got = [obs]
    rewards = []
    for a in actions:
        obs, r, _, _, info = venv.step(a)
        got.append(obs)
        rewards.append(r)
    for i in range(n):
        env = gym.make(env_id, scenario="heldout", side=side, **short)
        o, _ = env.reset(seed=seed + i)
        want, want_r, done = [o], [], False
        for a in actions[:, i]:
            if done:  # Gymnasium's next-step autoreset: the action is ignored, reward 0
                (o, _), r = env.reset(), 0.0
                done = False
            else:
                o, r, term, trunc, _ = env.step(a)
                done = term or trunc
            want.append(o)
            want_r.append(r)
        assert np.array([g[i] for g in got]).tobytes() == np.array(want).tobytes()
        assert np.array([r[i] for r in rewards]).tobytes() == np.array(want_r).tobytes()
    with pytest.raises(ConfigError, match="'NextStep', 'SameStep', got 'Disabled'"):
        ResidualVectorEnv(task, n, autoreset_mode="Disabled")


def test_team_next_step_autoreset_is_the_native_env_with_the_fixed_side_reset_on_restart():
    from smc_gym.baselines import make_controller

    n, seed, limit = 2, 30, 0.01
    team = _team(scenario="randomized", mode="slave", fixed="smc", time_limit=limit)
    rows, _ = team.reset(seed=seed)
    assert team.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    steps = 3 * round(limit / team.nominal.control_dt) + 3
    # the loop a Gymnasium user writes around the native env: the fixed master is the SMC,
    # reset for the sub-envs that started a new episode on this step
    ref = gym.make_vec(B, num_envs=n, scenario="randomized", time_limit=limit)
    obs, _ = ref.reset(seed=seed)
    smc = make_controller("bilateral", "smc", team.nominal, n)
    smc.reset()
    a = smc.act(obs)
    restart = np.zeros(n, dtype=bool)
    restarts = 0
    for _ in range(steps):
        rows, r, term, trunc, _ = team.step(np.full((n, 1), 0.1, np.float32))
        a[:, 1] = 0.1
        obs, _, term_ref, trunc_ref, info = ref.step(a.astype(np.float32))
        if restart.any():
            smc.reset(restart)
            restarts += int(restart.sum())
        a = smc.act(obs)
        assert np.array_equal(rows[:, :11], obs[:, 11:])
        assert np.array_equal(term, term_ref) and np.array_equal(trunc, trunc_ref)
        assert np.array_equal(r, info["reward_slave"])
        restart = term_ref | trunc_ref
    assert restarts >= 2 * n


def test_training_requests_same_step_explicitly():
    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.train import make_train_env

    configs = ("contact_ppo", "contact_residual_ppo", "bilateral_two_agent_shared_ppo")
    for name in configs:
        cfg = train_config.load(CONFIGS / f"{name}.yaml", ["train.num_envs=2"])
        env, _ = make_train_env(cfg)
        # VecNormalize > (RewardFloor, on by default) > VecMonitor > SB3VecEnv > VectorEnv
        gym_venv = env.venv
        while not isinstance(gym_venv, gym.vector.VectorEnv):
            gym_venv = gym_venv.venv
        assert gym_venv.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP, name
        env.close()
