"""Rough edges a user meets first: other libraries on the native vector envs (TorchRL, skrl,
BenchMARL), the documented export recipes, units and failures in the CLI's output, and
errors that name what was wrong and what is accepted."""

from __future__ import annotations

import importlib.util
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv
from in_process import one_line_exit_2, run

from smc_gym.agents.cli._common import (
    METRIC_UNITS,
    failure_summary,
    metric_unit,
    missing_extra,
)
from smc_gym.agents.cli.evaluate import score_line
from smc_gym.agents.core.rollout import rollout_batched, run_episode
from smc_gym.agents.core.seeds import eval_seeds
from smc_gym.agents.learning import outside
from smc_gym.agents.learning.refs import controller_factory
from smc_gym.tasks import TASK_SPECS
from smc_gym.vector import SimVectorEnv

# TorchScript is deprecated in favour of torch.export; both formats are read
pytestmark = pytest.mark.filterwarnings("ignore:`torch.jit.*:DeprecationWarning")

REPO = Path(__file__).resolve().parents[1]
SHORT = {"time_limit": 0.3}
TASKS = list(TASK_SPECS)




# --- TorchRL and skrl on the native vector envs ----------------------------------------------

@pytest.mark.parametrize("task", TASKS)
def test_the_autoreset_mode_torchrl_reads_is_what_was_asked_for(task):
    # torchrl's GymWrapper (gymnasium >= 1.1) reads env.autoreset_mode and refuses anything
    # but SAME_STEP or DISABLED; the default is Gymnasium's NEXT_STEP, hence the docs' snippet
    env_id = TASK_SPECS[task].env_id
    assert gym.make_vec(env_id, num_envs=2).autoreset_mode is AutoresetMode.NEXT_STEP
    for mode in (AutoresetMode.SAME_STEP, AutoresetMode.DISABLED):
        env = gym.make_vec(env_id, num_envs=2, autoreset_mode=mode.value)
        assert env.autoreset_mode is mode and env.metadata["autoreset_mode"] is mode


def test_torchrl_wraps_the_native_vector_env_with_same_step():
    pytest.importorskip("torchrl")
    from torchrl.envs import GymWrapper

    with pytest.raises(RuntimeError, match="SAME_STEP or DISABLED"):
        GymWrapper(gym.make_vec("smc_gym/Contact1D-v0", num_envs=2))
    env = GymWrapper(gym.make_vec("smc_gym/Contact1D-v0", num_envs=3, autoreset_mode="SameStep",
                                  time_limit=0.005))
    env.set_seed(0)
    td = env.rollout(12, break_when_any_done=False)
    done = td["next", "done"][0, :, 0]
    assert done.tolist() == [False] * 4 + [True] + [False] * 4 + [True] + [False] * 2
    # the ending step's next observation is the ended episode's; the next step starts anew
    assert td["next", "t"][0, 4] == pytest.approx(0.005) and td["t"][0, 5] == 0.0


@pytest.mark.parametrize("task", TASKS)
def test_every_native_vector_env_lists_gymnasium_vector_env_among_its_bases(task):
    # skrl.envs.wrappers.torch.wrap_env(env, wrapper="auto") picks its Gymnasium wrapper when a
    # class of type(env).__bases__ or type(env.unwrapped).__bases__ comes from gymnasium; it
    # does not look further up the MRO
    env = gym.make_vec(TASK_SPECS[task].env_id, num_envs=2)
    cls = type(env.unwrapped)
    assert VectorEnv in cls.__bases__
    assert cls.__mro__[1:] == SimVectorEnv.__mro__  # listing it again changed nothing else
    assert any(str(b).startswith("<class 'gymnasium.") for b in cls.__bases__)


def test_skrl_detects_the_native_vector_env_as_gymnasium():
    pytest.importorskip("skrl")
    torch = pytest.importorskip("torch")
    from skrl.envs.wrappers.torch import wrap_env

    for task in TASKS:
        env = gym.make_vec(TASK_SPECS[task].env_id, num_envs=4, autoreset_mode="SameStep")
        wrapped = wrap_env(env, verbose=False)
        assert type(wrapped).__name__ == "GymnasiumWrapper" and wrapped.num_envs == 4
        obs, _ = wrapped.reset()
        act_dim = wrapped.action_space.shape[0]
        assert tuple(wrapped.step(torch.zeros(4, act_dim))[0].shape) == tuple(obs.shape)


# --- the export recipes of docs/outside_policies.md ------------------------------------------

@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A small network exported as docs/outside_policies.md says: ``.pt2`` by torch.export and
    ``.onnx`` by torch's ONNX exporter, both with a dynamic batch axis, and one sidecar."""
    torch = pytest.importorskip("torch")
    for name in ("onnx", "onnxscript", "onnxruntime"):
        pytest.importorskip(name)
    d = tmp_path_factory.mktemp("export")
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(11, 8), torch.nn.Tanh(), torch.nn.Linear(8, 1))
    with torch.no_grad():  # a small feedback on e_x and e_v (channels 8, 9): episodes survive
        net[0].weight.mul_(0.1)
        net[0].weight[0, 8], net[0].weight[0, 9] = 0.5, 0.05
        net[2].weight.zero_()
        net[2].weight[0, 0] = 2.0
    net = net.eval()
    example = (torch.zeros(2, 11),)
    batch = torch.export.Dim("batch")
    program = torch.export.export(net, example, dynamic_shapes=({0: batch},))
    torch.export.save(program, str(d / "policy.pt2"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(net, example, str(d / "policy.onnx"), input_names=["obs"],
                          output_names=["action"], dynamic_shapes=({0: batch},), verbose=False)
    outside.write_sidecar(d / "policy.yaml", "contact", "clip")
    return d, net


def test_the_onnx_recipe_writes_its_weights_beside_the_model(exported):
    import onnx

    d, _ = exported
    assert (d / "policy.onnx.data").is_file()  # external data, named after the model file
    graph = onnx.load(str(d / "policy.onnx"), load_external_data=False).graph
    dims = graph.input[0].type.tensor_type.shape.dim
    assert isinstance(dims[0].dim_param, str) and dims[0].dim_param and dims[1].dim_value == 11
    # the digest a benchmark pins covers the weights: changing them changes the reference
    pinned = outside.load_policy_file(d / "policy.onnx").pinned
    data = (d / "policy.onnx.data").read_bytes()
    try:
        (d / "policy.onnx.data").write_bytes(data[:-4] + b"\0\0\0\0")
        with pytest.raises(outside.OutsidePolicyError, match="changed since it was pinned"):
            outside.load_policy_file(pinned)
    finally:
        (d / "policy.onnx.data").write_bytes(data)


def test_a_missing_onnx_data_file_is_one_line_naming_it(exported, tmp_path, capsys):
    d, _ = exported
    for name in ("policy.onnx", "policy.yaml"):
        (tmp_path / name).write_bytes((d / name).read_bytes())
    err = one_line_exit_2(capsys, ["evaluate", str(tmp_path / "policy.onnx"), "--episodes", "1",
                                   "--quiet", "--no-reference"], "policy.onnx.data")
    assert "keep it beside the model" in err


@pytest.mark.parametrize("batch", [1, 3, 7])
def test_the_exported_files_take_any_batch_and_give_the_modules_actions(exported, batch):
    import torch

    d, net = exported
    obs = np.random.default_rng(batch).normal(size=(batch, 11)).astype(np.float32)
    with torch.no_grad():
        want = np.clip(net(torch.from_numpy(obs)).numpy().astype(np.float64), -1, 1)
    nominal = gym.make("smc_gym/Contact1D-v0").unwrapped.nominal
    for name in ("policy.pt2", "policy.onnx"):
        _, factory, _ = controller_factory(str(d / name))
        got = factory(nominal, batch).act(obs)
        if name.endswith(".pt2"):  # torch's own kernels
            assert got.tobytes() == want.tobytes()
        else:  # onnxruntime's kernels: float32 rounding
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def test_the_exported_files_are_scored_on_evaluation_seeds(exported):
    d, _ = exported
    seeds = list(eval_seeds(3))
    scores = {}
    for name in ("policy.pt2", "policy.onnx"):
        task, factory, _ = controller_factory(str(d / name))
        trajs = rollout_batched(task, factory, "randomized", seeds, env_overrides=SHORT)
        assert [t.meta["seed"] for t in trajs] == seeds
        scores[name] = [t.metrics() for t in trajs]
    for a, b in zip(scores["policy.pt2"], scores["policy.onnx"], strict=True):
        assert np.isfinite(a["cost"]) and not a["failed"]
        assert b["cost"] == pytest.approx(a["cost"], rel=1e-3)


# --- units and failures in the CLI's output --------------------------------------------------

#: the units the metric functions' docstrings give (smc_gym.metrics, smc_gym.piezo.metrics)
DOCUMENTED = {"contact": {"track_rmse": "m", "force_rms": "N", "u_tv": "unit/s",
                          "u_rms": "unit", "sat_frac": "1", "cost": "1"},
              "piezo": {"track_rmse": "m", "impact_peak": "N", "u_tv": "V/s", "u_rms": "V"},
              "bilateral": {"pos_rmse": "m", "pos_nrmse": "1", "force_rmse": "N",
                            "passivity_min": "J", "u_tv_m": "N/s", "u_tv_s": "N/s"}}


@pytest.mark.parametrize("task", TASKS)
def test_every_metric_of_every_task_has_its_unit(task):
    metrics = run_episode(task, "smc", TASK_SPECS[task].default_scenario, 0, SHORT).metrics()
    missing = sorted(set(metrics) - set(METRIC_UNITS))
    assert not missing, f"add the units of {missing} to METRIC_UNITS"
    assert all(metric_unit(task, k) and "{" not in metric_unit(task, k) for k in metrics)
    assert {k: metric_unit(task, k) for k in DOCUMENTED[task]} == DOCUMENTED[task]


def _table(out: str) -> dict[str, list[str]]:
    """The rows of a printed table after its ``---`` rule, by their first cell."""
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("---"))
    rows = [ln.split() for ln in lines[start + 1:] if ln.strip() and ln[0] != " "]
    return {r[0]: r[1:] for r in rows if len(r) > 1}


def test_simulate_prints_units_and_small_values_with_significant_digits(capsys):
    code, out, err = run(capsys, "simulate", "--task", "bilateral", "--set", "env.time_limit=0.3")
    assert code == 0, err
    assert out.splitlines()[1].split() == ["metric", "value", "unit"]
    rows = _table(out)
    want = run_episode("bilateral", "smc", "sponge", 0, SHORT).metrics()
    assert 0 < want["pos_rmse"] < 1e-4  # would print as 0.000 with three decimals
    assert rows["pos_rmse"] == [f"{want['pos_rmse']:.4g}", "m"]
    assert rows["passivity_min"][-1] == "J" and rows["u_tv_m"][-1] == "N/s"


def test_simulate_names_the_failure_and_when(capsys):
    code, out, err = run(capsys, "simulate", "--controller", "zero", "--set", "env.v0=10",
                         "--set", "env.obstacle=false", "--set", "env.time_limit=0.5")
    assert code == 0, err
    head = out.splitlines()[0]
    assert "FAILED at t = 0.406 s: left the workspace |x| > x_limit" in head, head
    assert _table(out)["track_rmse"][-1] == "m" and _table(out)["failed"] == ["1", "-"]


def test_evaluate_names_the_failures_and_their_seeds(capsys):
    code, out, err = run(capsys, "evaluate", "zero", "--task", "contact", "--scenario",
                         "randomized", "--episodes", "4", "--quiet", "--no-reference",
                         "--set", "env.time_limit=0.5")
    assert code == 0, err
    trajs = rollout_batched("contact", "zero", "randomized", list(eval_seeds(4)),
                            env_overrides={"time_limit": 0.5})
    failed = [(t.meta["seed"], t.meta["failure"]) for t in trajs if t.meta["failure"]]
    assert failed, "the case needs a failing episode"
    head = out.splitlines()[0]
    assert head.endswith(f"{len(failed)} failures: {failure_summary(failed)}"), head
    assert "left the workspace" in head and str(failed[0][0]) in head
    assert out.splitlines()[1].split()[-1] == "unit" and _table(out)["u_tv"][-1] == "unit/s"


def test_failure_summary_groups_by_kind_and_shortens_long_lists():
    got = failure_summary([(1, "a"), (2, "b"), (3, "a"), (4, "a"), (5, "a")], limit=2)
    assert got == "a (seeds 1, 3 and 2 more), b (seed 2)"


def test_score_line_keeps_small_shares_and_scores():
    import dataclasses

    from smc_gym.agents.core.stats import compare

    sc = dataclasses.replace(
        compare([[1.0] * 10], [[1.0] * 10]), score_ci=[1.2e-4, 3.4e-4], score_geomean=2.2e-4,
        p_improve=0.004, wins=0, ties=1, distinct_episodes=125, failures=0,
        failures_reference=0, mean_ratio=3e-4, verdict="worse", interval_covers=None)
    line = score_line(sc)
    assert "geometric mean 0.00022 [0.00012, 0.00034]" in line
    assert "share of seeds won 0.004 (0 won, 1 tied of 125 distinct episodes)" in line
    assert "0.00 " not in line and "0.000 " not in line


# --- errors: one line, naming what was wrong and what is accepted ----------------------------

def test_importing_the_pettingzoo_views_without_pettingzoo_names_the_marl_extra(monkeypatch):
    for name in [m for m in sys.modules if m == "smc_gym.pz" or m.startswith("smc_gym.pz.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pettingzoo", None)  # what an absent package looks like
    with pytest.raises(ImportError, match=r'pip install "smc-gym\[marl\]"') as info:
        importlib.import_module("smc_gym.pz")
    assert info.value.name == "pettingzoo"  # the CLI maps it to the extra, like any other
    assert missing_extra(info.value, "the demo command").startswith(
        "the demo command needs pettingzoo, which is not installed; install the marl extra")


def test_a_missing_extra_is_named_in_a_sentence(monkeypatch, capsys, tmp_path):
    exc = ModuleNotFoundError("No module named 'torch'", name="torch")
    assert missing_extra(exc, "the train command") == (
        'the train command needs torch, which is not installed; install the rl extra: '
        'pip install "smc-gym[rl]" (the CPU build of torch first: pip install "torch<2.14" '
        '--index-url https://download.pytorch.org/whl/cpu)')
    monkeypatch.setitem(sys.modules, "optuna", None)
    (tmp_path / "t.yaml").write_text("name: x\n")
    err = one_line_exit_2(capsys, ["tune", str(tmp_path / "t.yaml")],
                          'smc-gym: error: the tune command needs optuna, which is not '
                          'installed; install the tune extra: pip install "smc-gym[tune]"')
    assert "tune this" not in err


@pytest.mark.parametrize(("sidecar", "needle"), [
    ("obs_mean: [0.0]", "unknown key 'obs_mean' (did you mean 'obs_norm'?); accepted: "
                        "description, obs_norm, output, scenario, state, task"),
    ("descriptoin: x", "unknown key 'descriptoin' (did you mean 'description'?)"),
    ("obs_norm: {means: [0.0]}", "unknown key 'obs_norm.means' (did you mean "
                                 "'obs_norm.mean'?); accepted: clip, mean, std, vecnormalize"),
])
def test_an_unknown_sidecar_key_gets_a_did_you_mean(tmp_path, sidecar, needle):
    p = tmp_path / "p.yaml"
    p.write_text(f"task: contact\noutput: clip\n{sidecar}\n")
    with pytest.raises(outside.OutsidePolicyError) as info:
        outside.read_sidecar(p)
    assert needle in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("suffix", [".pt", ".pt2"])
def test_a_policy_of_the_wrong_input_size_is_one_clean_line(tmp_path, capsys, suffix):
    torch = pytest.importorskip("torch")
    net = torch.nn.Sequential(torch.nn.Linear(10, 4), torch.nn.Tanh(),
                              torch.nn.Linear(4, 1)).eval()
    path = tmp_path / f"p{suffix}"
    example = (torch.zeros(2, 10),)
    if suffix == ".pt":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.jit.trace(net, example).save(str(path))
    else:
        program = torch.export.export(net, example,
                                      dynamic_shapes=({0: torch.export.Dim("batch")},))
        torch.export.save(program, str(path))
    outside.write_sidecar(tmp_path / "p.yaml", "contact", "clip")
    err = one_line_exit_2(capsys, ["evaluate", str(path), "--episodes", "1", "--quiet",
                                   "--no-reference"],
                          "a contact policy takes float32 observations of shape (batch, 11)")
    assert "on observations of shape (2, 11)" in err
    assert err.count("Error:") == 1, err  # the network's own exception, named once


def test_brief_names_an_exception_once():
    inner = RuntimeError("The following operation failed in the TorchScript interpreter.\n"
                         "RuntimeError: mat1 and mat2 shapes cannot be multiplied")
    assert outside._brief(inner) == "RuntimeError: mat1 and mat2 shapes cannot be multiplied"
    assert outside._brief(ValueError("boom")) == "ValueError: boom"
    assert outside._brief(KeyError()) == "KeyError"


@pytest.fixture
def outside_checkout(tmp_path, monkeypatch):
    """The working directory is ``tmp_path`` and the checkout is off ``sys.path`` (pytest puts
    the repository root there, where ``baselines/`` and ``agents/`` would import under their
    old names): what a user's own project sees."""
    monkeypatch.chdir(tmp_path)
    keep = [p for p in sys.path if p not in ("", ".") and Path(p).resolve() != REPO]
    monkeypatch.setattr(sys, "path", keep)
    for name in [m for m in sys.modules if m.partition(".")[0] in outside.MOVED]:
        monkeypatch.delitem(sys.modules, name)
    return tmp_path


@pytest.mark.parametrize(("ref", "needle"), [
    ("baselines.contact:ContactPD", "write 'smc_gym.baselines.contact:ContactPD'"),
    ("agents.learning.outside:callable_factory",
     "write 'smc_gym.agents.learning.outside:callable_factory'"),
    ("agents.nothing_here:make", "smc-gym's agents/ installs as smc_gym.agents (the old "
                                 "top-level name 'agents' is gone), but there is no module "
                                 "'smc_gym.agents.nothing_here' either"),
])
def test_an_old_import_name_hints_at_the_new_one(outside_checkout, capsys, ref, needle):
    err = one_line_exit_2(capsys, ["evaluate", ref, "--task", "contact", "--episodes", "1",
                                   "--quiet", "--no-reference"], needle)
    assert f"cannot import module {ref.partition('.')[0]!r}" in err


def test_a_users_own_agents_package_gets_the_plain_error(outside_checkout, capsys):
    (outside_checkout / "agents").mkdir()
    (outside_checkout / "agents" / "__init__.py").write_text("")
    err = one_line_exit_2(capsys, ["evaluate", "agents.mine:make", "--task", "contact",
                                   "--episodes", "1", "--quiet", "--no-reference"],
                          "cannot import module 'agents.mine'")
    assert "smc_gym" not in err


# --- BenchMARL -------------------------------------------------------------------------------

def test_the_benchmarl_example_builds_and_steps_the_bilateral_env():
    pytest.importorskip("benchmarl")
    pytest.importorskip("pettingzoo")
    from torchrl.envs.utils import check_env_specs

    spec = importlib.util.spec_from_file_location("benchmarl_task",
                                                  REPO / "examples" / "benchmarl_task.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    task = example.SmcGymTask.BILATERAL.get_task(config={"scenario": "sponge", "max_cycles": 40})
    env = task.get_env_fun(num_envs=1, continuous_actions=True, seed=0, device="cpu")()
    check_env_specs(env)
    assert task.group_map(env) == {"agents": ["master", "slave"]}
    assert task.max_steps(env) == 40
    assert task.supports_continuous_actions() and not task.supports_discrete_actions()
    td = env.rollout(5)
    assert tuple(td["agents", "observation"].shape) == (5, 2, 11)
    assert tuple(td["next", "agents", "reward"].shape) == (5, 2, 1)
    assert set(task.observation_spec(env)["agents"].keys()) == {"observation"}
