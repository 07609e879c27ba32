"""Outside policies (smc_gym.agents.learning.outside): module:callable references, TorchScript
and ONNX files with their sidecar, the folder-vs-name rule of references, benchmark entries and
``smc-gym evaluate`` on them; every bad one a one-line error (exit code 2 on the CLI)."""

from __future__ import annotations

import json
import pickle
import shutil
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from in_process import one_line_exit_2, run

from smc_gym.agents.benchmark.config import SHIPPED_DIR, resolve
from smc_gym.agents.core.rollout import rollout_batched
from smc_gym.agents.learning import outside
from smc_gym.agents.learning.refs import controller_factory, reference_kind
from smc_gym.config import ConfigError
from smc_gym.contact import OBS_FIELDS, ContactNominal
from smc_gym.tasks import TASK_SPECS

torch = pytest.importorskip("torch")
# TorchScript is deprecated in favour of torch.export; both formats are read
pytestmark = pytest.mark.filterwarnings("ignore:`torch.jit.*:DeprecationWarning")

SHORT = {"time_limit": 0.2}
SHORT_SET = ["--set", "env.time_limit=0.2"]
MODULE = "smc_gym_test_outside_policies"
BROKEN = "smc_gym_test_outside_broken"

#: the fixture module of module:callable references
POLICIES = '''
import numpy as np
from smc_gym.baselines import make_controller


def make_pd(nominal, num_envs):
    return make_controller("contact", "pd", nominal, num_envs)


class Const:
    def __init__(self, num_envs, value=0.0, nan_at=None, shape=None):
        self.n, self.value, self.nan_at, self.shape, self.k = num_envs, value, nan_at, shape, 0
        self.masks = []

    def reset(self, mask=None):
        self.masks.append(mask)
        self.k = 0

    def act(self, obs):
        obs *= 0.0  # in place: must not reach the env
        a = np.full(self.shape or (self.n, 1), self.value)
        if self.k == self.nan_at:
            a[1, 0] = np.nan
        self.k += 1
        return a


def nan_at_5(nominal, num_envs):
    return Const(num_envs, nan_at=5)


def too_big(nominal, num_envs):
    return Const(num_envs, value=1.5)


def flat(nominal, num_envs):
    return Const(num_envs, shape=(num_envs,))


def no_act(nominal, num_envs):
    return object()


def factory_raises(nominal, num_envs):
    raise ValueError("no gains for this plant")


class Raises(Const):
    def act(self, obs):
        raise RuntimeError("boom")


def act_raises(nominal, num_envs):
    return Raises(num_envs)


class Diag(Const):
    def __init__(self, num_envs, name):
        super().__init__(num_envs)
        self.name = name

    def diagnostics(self):
        return {self.name: np.ones(self.n)}


def diag_signal(nominal, num_envs):
    return Diag(num_envs, "x")


def diag_ok(nominal, num_envs):
    return Diag(num_envs, "gain")


NOT_CALLABLE = 3
'''


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """The working directory is ``tmp_path`` with the fixture modules; ``sys.path`` and the
    imported modules are restored afterwards."""
    (tmp_path / f"{MODULE}.py").write_text(POLICIES)
    (tmp_path / f"{BROKEN}.py").write_text("import smc_gym_no_such_module_anywhere\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", ".")])
    yield tmp_path
    for name in (MODULE, BROKEN):
        sys.modules.pop(name, None)




# --- module:callable -----------------------------------------------------------------------------

def test_a_callable_is_the_controller_it_returns_bit_for_bit(in_tmp):
    task, factory, label = controller_factory(f"{MODULE}:make_pd", "contact")
    assert (task, label) == ("contact", f"{MODULE}:make_pd")
    a = rollout_batched("contact", factory, "randomized", [3, 4], env_overrides=SHORT)
    b = rollout_batched("contact", "pd", "randomized", [3, 4], env_overrides=SHORT)
    for x, y in zip(a, b, strict=True):
        assert x.signals["u"].tobytes() == y.signals["u"].tobytes()
        assert x.metrics() == y.metrics()
        assert x.meta["controller"] == f"{MODULE}:make_pd"


def test_a_callable_gets_copies_of_the_observations_and_its_reset_masks(in_tmp):
    _, factory, _ = controller_factory(f"{MODULE}:diag_ok", "contact")
    ctrl = factory(ContactNominal(1.0, 1.0, 100.0, 1e-3), 3)
    obs = np.ones((3, 11), dtype=np.float32)
    assert ctrl.act(obs).shape == (3, 1) and (obs == 1).all()
    assert list(ctrl.diagnostics()) == ["gain"]
    ctrl.reset(np.array([True, False, True]))
    ctrl.reset()
    assert ctrl.inner.masks[0].tolist() == [True, False, True] and ctrl.inner.masks[1] is None


@pytest.mark.parametrize("name,needle", [
    ("nan_at_5", "gave a non-finite action (nan) at step 5 (t = 0.005 s) in env 1 of 3"),
    ("too_big", "gave an action outside [-1, 1] (1.5) at step 0"),
    ("flat", "returned actions of shape (3,) at step 0 (t = 0 s); the protocol asks for "
             "(num_envs, act_dim) = (3, 1)"),
    ("no_act", "returned a object without an act() method"),
    ("factory_raises", "(nominal, 3) raised ValueError: no gains for this plant"),
    ("act_raises", "act raised RuntimeError: boom at step 0"),
    ("diag_signal", "diagnostic name 'x' is not accepted"),
])
def test_a_callable_that_breaks_the_protocol_is_a_one_line_error(in_tmp, name, needle):
    _, factory, _ = controller_factory(f"{MODULE}:{name}", "contact")
    with pytest.raises(outside.OutsidePolicyError) as info:
        rollout_batched("contact", factory, "nominal", [0, 1, 2], env_overrides=SHORT)
    assert needle in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("ref,needle", [
    (f"{MODULE}:nope", f"module '{MODULE}' has no attribute 'nope'"),
    (f"{MODULE}:NOT_CALLABLE", "'NOT_CALLABLE' is a int, not a callable"),
    ("smc_gym_no_such_policies:make", "cannot import module 'smc_gym_no_such_policies'"),
    (f"{BROKEN}:make", f"importing module '{BROKEN}' raised ModuleNotFoundError"),
])
def test_a_bad_callable_reference_is_one_line_exit_2(in_tmp, capsys, ref, needle):
    one_line_exit_2(capsys, ["evaluate", ref, "--task", "contact"], needle)


def test_a_callable_needs_a_task(in_tmp, capsys):
    one_line_exit_2(capsys, ["evaluate", f"{MODULE}:make_pd"], "is a module:callable and "
                    "needs --task")


def test_evaluate_a_callable_prints_the_baselines_numbers(in_tmp, capsys):
    argv = ["--task", "contact", "--scenario", "randomized", "--episodes", "10", "--json",
            "--quiet", *SHORT_SET]
    code, out, err = run(capsys, "evaluate", f"{MODULE}:make_pd", *argv)
    assert code == 0, err
    got = json.loads(out)
    code, out, err = run(capsys, "evaluate", "pd", *argv)
    want = json.loads(out)
    assert got["controller"] == f"{MODULE}:make_pd"
    assert got["metrics"] == want["metrics"] and got["score"] == want["score"]


# --- policy files --------------------------------------------------------------------------------

def _pd_weights() -> np.ndarray:
    """The PD baseline (kp = 8000, kd = 80, u_max = 100 N) as a row over the observation."""
    idx = {name: i for i, (name, _) in enumerate(OBS_FIELDS)}
    scale = {name: s for name, s in OBS_FIELDS}
    w = np.zeros(len(OBS_FIELDS))
    for name, gain, sign in (("x_ref", 8000.0, 1), ("x", 8000.0, -1), ("v_ref", 80.0, 1),
                             ("v", 80.0, -1)):
        w[idx[name]] = sign * gain * scale[name] / 100.0
    return w


class LinearPolicy(torch.nn.Module):
    """clip(W obs) written on the normalised observation z: W obs = (W std) z + W mean."""

    def __init__(self, w: np.ndarray, mean: np.ndarray, std: np.ndarray) -> None:
        super().__init__()
        self.lin = torch.nn.Linear(len(w), 1)
        with torch.no_grad():
            self.lin.weight.copy_(torch.tensor(w * std)[None])
            self.lin.bias.copy_(torch.tensor([w @ mean]))

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return torch.clamp(self.lin(z), -1.0, 1.0)


class Integrator(torch.nn.Module):
    """A recurrent policy: h <- h + e_x (obs entry 8), action = clip(0.5 h)."""

    def forward(self, obs: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = h + obs[:, 8:9]
        return torch.clamp(0.5 * h, -1.0, 1.0), h


class Noisy(torch.nn.Module):
    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return torch.tanh(z[:, :1] + torch.randn(z.shape[0], 1))


class Constant(torch.nn.Module):
    def __init__(self, value: float) -> None:
        super().__init__()
        self.value = value

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return torch.full((z.shape[0], 1), self.value)


class NanLater(torch.nn.Module):
    """Finite until the reference passes x_ref = 0.15 m (obs entry 3 > 0.3)."""

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return torch.where(z[:, 3:4] > 0.3, torch.full_like(z[:, :1], float("nan")),
                           torch.zeros_like(z[:, :1]))


def to_onnx(module: torch.nn.Module, path: Path, n_inputs: int = 1, dynamic: bool = True,
            state_dim: int = 1) -> None:
    """TorchScript-based exporter: needs only ``onnx`` and is fast enough for tests."""
    names = ["obs"] + [f"state_{i}" for i in range(n_inputs - 1)]
    outs = ["action"] + [f"state_{i}_out" for i in range(n_inputs - 1)]
    args = (torch.zeros(2, 11),) + tuple(torch.zeros(2, state_dim) for _ in names[1:])
    axes = {n: {0: "batch"} for n in names + outs} if dynamic else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module, args, str(path), dynamo=False, input_names=names,
                          output_names=outs, dynamic_axes=axes)


@pytest.fixture(scope="module")
def pd_files(tmp_path_factory) -> tuple[Path, LinearPolicy, outside.ObsNorm]:
    """The PD baseline as a linear torch module on normalised observations, saved as
    TorchScript (pd.pt), a torch.export program (pd.pt2) and ONNX (pd.onnx), with the one
    sidecar pd.yaml."""
    pytest.importorskip("onnx")
    d = tmp_path_factory.mktemp("pd")
    rng = np.random.default_rng(0)
    mean, std = rng.normal(size=11) * 0.1, rng.uniform(0.5, 2.0, size=11)
    module = LinearPolicy(_pd_weights(), mean, std).eval()
    torch.jit.script(module).save(str(d / "pd.pt"))
    program = torch.export.export(module, (torch.zeros(2, 11),),
                                  dynamic_shapes=({0: torch.export.Dim("batch")},))
    torch.export.save(program, str(d / "pd.pt2"))
    to_onnx(module, d / "pd.onnx")
    outside.write_sidecar(d / "pd.yaml", "contact", "action", obs_mean=mean, obs_std=std,
                          clip=50.0, scenario="randomized")
    return d, module, outside.ObsNorm(mean, std, 50.0)


@pytest.mark.parametrize("name", ["pd.pt", "pd.pt2", "pd.onnx"])
def test_a_policy_file_gives_the_torch_modules_actions(pd_files, name):
    d, module, norm = pd_files
    if name.endswith(".onnx"):
        pytest.importorskip("onnxruntime")
    policy = outside.load_policy_file(d / name)
    ctrl = policy.factory()(ContactNominal(1.0, 1.0, 100.0, 1e-3), 64)
    obs = np.random.default_rng(1).normal(size=(64, 11)).astype(np.float32) * 0.2
    got = ctrl.act(obs)
    with torch.no_grad():
        want = module(torch.from_numpy(norm.apply(obs))).numpy().astype(np.float64)
    assert (np.abs(want) < 1).any() and (np.abs(want) == 1).any()  # both regimes
    if not name.endswith(".onnx"):  # torch's own kernels
        assert got.tobytes() == want.tobytes()
    else:  # onnxruntime's own kernels: float32 rounding
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


@pytest.mark.parametrize("name", ["pd.pt", "pd.pt2", "pd.onnx"])
def test_a_policy_file_reproduces_the_pd_baseline(pd_files, name):
    d, _, _ = pd_files
    if name.endswith(".onnx"):
        pytest.importorskip("onnxruntime")
    task, factory, label = controller_factory(str(d / name))
    assert task == "contact" and factory.scenario == "randomized"
    got = rollout_batched(task, factory, "randomized", [1, 2], env_overrides=SHORT)
    want = rollout_batched(task, "pd", "randomized", [1, 2], env_overrides=SHORT)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_allclose(a.signals["u"], b.signals["u"], rtol=0, atol=1e-3)
        assert a.metrics()["cost"] == pytest.approx(b.metrics()["cost"], rel=1e-3)


def test_the_same_file_gives_the_same_trajectory_bit_for_bit(pd_files):
    d, _, _ = pd_files
    _, factory, _ = controller_factory(str(d / "pd.pt"))
    a, b = (rollout_batched("contact", factory, "randomized", [5], env_overrides=SHORT)[0]
            for _ in range(2))
    assert all(a.signals[k].tobytes() == b.signals[k].tobytes() for k in a.signals)


def test_evaluate_a_policy_file_takes_the_sidecars_scenario(pd_files, capsys):
    d, _, _ = pd_files
    code, out, err = run(capsys, "evaluate", str(d / "pd.pt"), "--episodes", "2", "--json",
                         "--quiet", "--no-reference", *SHORT_SET)
    assert code == 0, err
    got = json.loads(out)
    assert got["scenario"] == "randomized" and got["task"] == "contact"
    assert got["controller"] == str(d / "pd.pt")


def test_a_policy_files_own_scenario_is_not_taken_for_its_selection_episode(pd_files, tmp_path,
                                                                            capsys):
    """A sidecar names the scenario a policy is for, not how its checkpoint was chosen: on that
    scenario, which samples nothing, the score is not marked "selected on the test episode",
    as the benchmark has it."""
    import shutil

    d, _, _ = pd_files
    shutil.copy(d / "pd.pt", tmp_path / "pd.pt")
    sidecar = yaml.safe_load((d / "pd.yaml").read_text())
    (tmp_path / "pd.yaml").write_text(yaml.safe_dump({**sidecar, "scenario": "nominal"}))
    # no overrides: the file's scenario exactly, as a run's on its training scenario
    code, out, err = run(capsys, "evaluate", str(tmp_path / "pd.pt"), "--episodes", "10",
                         "--json", "--quiet")
    assert code == 0, err
    got = json.loads(out)
    assert got["scenario"] == "nominal" and not got["score"]["selected_on_test"]
    assert got["score"]["verdict"] == "n = 1"  # contact's nominal episodes are all alike


@pytest.mark.parametrize("fmt", ["pt", "onnx"])
def test_a_recurrent_policy_keeps_its_state_until_reset(tmp_path, fmt):
    if fmt == "onnx":
        pytest.importorskip("onnxruntime")
        pytest.importorskip("onnx")
        to_onnx(Integrator(), tmp_path / "rnn.onnx", n_inputs=2)
    else:
        torch.jit.script(Integrator()).save(str(tmp_path / "rnn.pt"))
    outside.write_sidecar(tmp_path / "rnn.yaml", "contact", "action", state=[[1]])
    _, factory, _ = controller_factory(str(tmp_path / f"rnn.{fmt}"))
    ctrl = factory(ContactNominal(1.0, 1.0, 100.0, 1e-3), 3)
    obs = np.zeros((3, 11), dtype=np.float32)
    obs[:, 8] = 1.0
    ctrl.reset()
    assert ctrl.act(obs)[:, 0].tolist() == [0.5] * 3
    assert ctrl.act(obs)[:, 0].tolist() == [1.0] * 3
    ctrl.reset(np.array([False, True, False]))
    assert ctrl.act(obs)[:, 0].tolist() == [1.0, 0.5, 1.0]
    trajs = rollout_batched("contact", factory, "randomized", [0, 1], env_overrides=SHORT)
    assert all(np.isfinite(t.metrics()["cost"]) for t in trajs)


def test_vecnormalize_statistics_normalise_like_sb3_bit_for_bit(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    vn = VecNormalize(DummyVecEnv([lambda: gym.make("smc_gym/Contact1D-v0")]), clip_obs=3.0)
    rng = np.random.default_rng(2)
    vn.obs_rms.mean = rng.normal(size=11)
    vn.obs_rms.var = rng.uniform(0.01, 4.0, size=11)
    vn.save(str(tmp_path / "stats.pkl"))
    vn.close()
    norm = outside.read_vecnormalize(tmp_path / "stats.pkl")
    obs = rng.normal(size=(16, 11)).astype(np.float32) * 3
    assert norm.apply(obs).tobytes() == vn.normalize_obs(obs).tobytes()
    torch.jit.script(Constant(0.0)).save(str(tmp_path / "p.pt"))
    outside.write_sidecar(tmp_path / "p.yaml", "contact", "clip", vecnormalize="stats.pkl")
    assert outside.load_policy_file(tmp_path / "p.pt").sidecar.obs_norm.clip == 3.0
    assert sb3.__version__


class _Evil:
    def __reduce__(self):
        return (print, ("this must never run",))


def _bad_case(d: Path, case: str) -> tuple[str, str]:
    """Write a bad policy or sidecar into ``d``; return (reference, expected message)."""
    good_sidecar = {"task": "contact", "output": "clip"}
    sidecar = dict(good_sidecar)
    ref = str(d / "p.pt")
    module: torch.nn.Module | None = Constant(0.0)
    needle = ""
    if case == "garbage-pt":
        module = None
        (d / "p.pt").write_bytes(b"not a model")
        needle = "is not a TorchScript file"
    elif case == "state-dict":
        module = None
        torch.save(Constant(0.0).state_dict() | {"w": torch.zeros(2)}, d / "p.pt")
        needle = "was written by torch.save (a pickled module or a state dict), not TorchScript"
    elif case == "pickled-module":
        module = None
        torch.save(LinearPolicy(np.ones(11), np.zeros(11), np.ones(11)), d / "p.pt")
        needle = "unpickling it would run code from the file"
    elif case == "garbage-onnx":
        ref = str(d / "p.onnx")
        (d / "p.onnx").write_bytes(b"\x08\x01garbage")
        needle = "cannot load ONNX file"
    elif case == "fixed-batch-onnx":
        ref = str(d / "p.onnx")
        to_onnx(LinearPolicy(np.ones(11), np.zeros(11), np.ones(11)), d / "p.onnx",
                dynamic=False)
        needle = "has a fixed batch size 2; export it with a dynamic batch axis"
    elif case == "onnx-state-missing":
        ref = str(d / "p.onnx")
        to_onnx(LinearPolicy(np.ones(11), np.zeros(11), np.ones(11)), d / "p.onnx")
        sidecar["state"] = [[4]]
        needle = "has 1 inputs; the sidecar's state asks for 2"
    elif case == "no-sidecar":
        sidecar = None
        needle = "p.yaml' does not exist; a policy file needs a sidecar"
    elif case == "sidecar-unknown-key":
        sidecar["obs_mean"] = [0.0] * 11
        needle = ("unknown key 'obs_mean' (did you mean 'obs_norm'?); accepted: description, "
                  "obs_norm, output")
    elif case == "sidecar-no-output":
        del sidecar["output"]
        needle = "'output' is a required property"
    elif case == "sidecar-bad-output":
        sidecar["output"] = "mean"
        needle = "output: 'mean' is not accepted; accepted: action, clip, tanh"
    elif case == "sidecar-short-mean":
        sidecar["obs_norm"] = {"mean": [0.0] * 3, "std": [1.0] * 3}
        needle = "obs_norm.mean has 3 numbers; task contact has obs_dim 11"
    elif case == "sidecar-zero-std":
        sidecar["obs_norm"] = {"mean": [0.0] * 11, "std": [0.0] + [1.0] * 10}
        needle = "obs_norm.std.0: 0.0 is less than or equal to the minimum of 0"
    elif case == "sidecar-nan-mean":
        sidecar["obs_norm"] = {"mean": [float("nan")] * 11, "std": [1.0] * 11}
        needle = "obs_norm.mean must be finite"
    elif case == "sidecar-mean-only":
        sidecar["obs_norm"] = {"mean": [0.0] * 11}
        needle = "obs_norm needs mean and std (and optionally clip), or vecnormalize alone"
    elif case == "sidecar-scenario":
        sidecar["scenario"] = "moon"
        needle = "unknown contact scenario 'moon'"
    elif case == "sidecar-not-mapping":
        sidecar = ["task", "contact"]
        needle = "must be a YAML mapping with task and output, got list"
    elif case == "evil-vecnormalize":
        (d / "stats.pkl").write_bytes(pickle.dumps(_Evil()))
        sidecar["obs_norm"] = {"vecnormalize": "stats.pkl"}
        needle = "refused global builtins.print"
    elif case == "missing-vecnormalize":
        sidecar["obs_norm"] = {"vecnormalize": "nope.pkl"}
        needle = "nope.pkl' does not exist"
    elif case == "stochastic":
        module = Noisy()
        needle = "gives different actions for the same observation and state"
    elif case == "out-of-range":
        module = Constant(2.0)
        sidecar["output"] = "action"
        needle = "gave an action outside [-1, 1] (2.0) at step 0"
    elif case == "nan-later":
        module = NanLater()
        needle = "gave a non-finite action (nan) at step"
    elif case == "not-a-policy-file":
        module = None
        ref = str(d / "p.txt")
        (d / "p.txt").write_text("hello")
        needle = "is a file but not a policy file"
    elif case == "missing-file":
        module = None
        ref = str(d / "none.onnx")
        needle = "none.onnx' does not exist"
    if module is not None and ref.endswith(".pt"):
        torch.jit.script(module).save(ref)
    if sidecar is not None:
        (d / "p.yaml").write_text(yaml.safe_dump(sidecar))
    return ref, needle


BAD_FILES = ["garbage-pt", "state-dict", "pickled-module", "garbage-onnx", "fixed-batch-onnx",
             "onnx-state-missing", "no-sidecar", "sidecar-unknown-key", "sidecar-no-output",
             "sidecar-bad-output", "sidecar-short-mean", "sidecar-zero-std", "sidecar-nan-mean",
             "sidecar-mean-only", "sidecar-scenario", "sidecar-not-mapping",
             "evil-vecnormalize", "missing-vecnormalize", "stochastic", "out-of-range",
             "nan-later", "not-a-policy-file", "missing-file"]


@pytest.mark.parametrize("case", BAD_FILES)
def test_a_bad_policy_file_or_sidecar_is_one_line_exit_2(tmp_path, capsys, case):
    if "onnx" in case:
        pytest.importorskip("onnxruntime")
        pytest.importorskip("onnx")
    ref, needle = _bad_case(tmp_path, case)
    one_line_exit_2(capsys, ["evaluate", ref, "--episodes", "1", "--quiet", "--scenario",
                             "nominal", "--no-reference"], needle)


def test_a_policy_file_of_another_task_is_refused(pd_files, capsys):
    d, _, _ = pd_files
    one_line_exit_2(capsys, ["evaluate", str(d / "pd.pt"), "--task", "bilateral"],
                    "is a contact policy (its sidecar says task: contact), not bilateral")


def test_a_pinned_file_that_changed_is_refused(pd_files, tmp_path):
    d, _, _ = pd_files
    for name in ("pd.pt", "pd.yaml"):
        shutil.copy(d / name, tmp_path / name)
    pinned = outside.load_policy_file(tmp_path / "pd.pt").pinned
    assert controller_factory(pinned)[0] == "contact"
    side = yaml.safe_load((tmp_path / "pd.yaml").read_text())
    (tmp_path / "pd.yaml").write_text(yaml.safe_dump({**side, "output": "clip"}))
    with pytest.raises(ConfigError, match="changed since it was pinned"):
        controller_factory(pinned)


# --- a baseline name against a folder of that name -----------------------------------------------

def test_a_baseline_name_wins_over_a_folder_written_as_a_path(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    shutil.copytree(SHIPPED_DIR / "contact_ppo" / "1", tmp_path / "smc")  # a run folder named smc
    (tmp_path / "pd").mkdir()  # a folder that is not a run folder
    assert reference_kind("smc") == "baseline" and reference_kind("./smc") == "run"
    assert controller_factory("smc", "contact")[1] == "smc"
    assert controller_factory("./smc", "contact")[2] == "contact_ppo/1"
    code, out, err = run(capsys, "evaluate", "smc", "--task", "contact", "--episodes", "1",
                         "--quiet", *SHORT_SET)
    assert code == 0, err
    assert out.startswith("smc on contact/nominal")
    one_line_exit_2(capsys, ["evaluate", "smc"], "'smc' is a baseline name and needs --task "
                    f"(one of {', '.join(TASK_SPECS)}); for the folder 'smc' write ./smc")
    one_line_exit_2(capsys, ["evaluate", "./pd", "--task", "contact"],
                    "'./pd' is a folder but not a run folder (no config.yaml); the baseline pd "
                    "is written without a path: pd")
    one_line_exit_2(capsys, ["evaluate", "smc-delay", "--task", "bilateral"],
                    "unknown bilateral controller 'smc-delay'")
    # a benchmark run entry keeps the path reading
    raw = {"name": "b", "episodes": 10, "timeseries": False, "entries": [{"run": "smc"}],
           "suites": [{"task": "contact", "scenario": "nominal", "env": SHORT}]}
    cfg = resolve(raw, base=tmp_path, runs_dir=tmp_path / "runs")
    assert cfg["entries"][0]["strata"][0]["ref"] == "./smc"


# --- benchmark entries ---------------------------------------------------------------------------

def test_a_benchmark_with_outside_entries_runs(pd_files, in_tmp, capsys):
    d, _, _ = pd_files
    raw = {"name": "outside", "episodes": 10, "timeseries": False,
           "entries": [{"baseline": "pd"}, {"policy": str(d / "pd.pt")},
                       {"policy": f"{MODULE}:make_pd", "task": "contact",
                        "label": "pd-callable"}],
           "suites": [{"task": "contact", "scenario": "randomized", "env": SHORT}]}
    config = in_tmp / "bench.yaml"
    config.write_text(yaml.safe_dump(raw))
    code, _, err = run(capsys, "benchmark", str(config), "--out-dir", str(in_tmp / "out"),
                       "--quiet", "--no-plots")
    assert code == 0, err
    res = json.loads((in_tmp / "out" / "outside" / "results.json").read_text())
    assert res["failed_cells"] == []
    rows = {r["entry"]: r for r in res["rows"]}
    assert set(rows) == {"smc", "pd", "pd.pt", "pd-callable"}
    assert rows["pd.pt"]["kind"] == rows["pd-callable"]["kind"] == "policy"
    assert rows["pd-callable"]["episode_costs"] == rows["pd"]["episode_costs"]
    np.testing.assert_allclose(rows["pd.pt"]["episode_costs"], rows["pd"]["episode_costs"],
                               rtol=1e-3)
    strata = [e["strata"][0]["ref"] for e in res["config"]["entries"]]
    assert strata[1].startswith(str((d / "pd.pt").resolve()) + outside.PIN)
    assert strata[2].startswith(f"{MODULE}:make_pd{outside.PIN}")


@pytest.mark.parametrize("entry,needle", [
    ({"policy": f"{MODULE}:make_pd"}, "entries[0]: policy 'smc_gym_test_outside_policies:"
                                      "make_pd' is a module:callable and needs task"),
    ({"agent": "contact_ppo", "task": "contact"},
     "entries[0]: task applies to policy and baseline entries only"),
    ({"policy": "p.txt"}, "entries[0]: policy 'p.txt' is neither module:callable nor a "
                          "policy file"),
    ({"policy": "nope.onnx"}, "entries[0]: policy file"),
    ({"policy": f"{MODULE}:nope", "task": "contact"}, "has no attribute 'nope'"),
    ({"policy": "x.pt", "task": "moon"}, "entries.0.task: 'moon' is not accepted"),
    ({"policy": "x.pt", "run": "y"}, "give exactly one of baseline, agent, run, train, policy; "
                                     "got run, policy"),
])
def test_a_bad_policy_entry_is_a_one_line_config_error(in_tmp, capsys, entry, needle):
    raw = {"name": "b", "episodes": 10, "entries": [entry],
           "suites": [{"task": "contact", "scenario": "nominal"}]}
    with pytest.raises(ConfigError) as info:
        resolve(raw, base=in_tmp)
    assert needle in str(info.value) and "\n" not in str(info.value)
    (in_tmp / "bad.yaml").write_text(yaml.safe_dump(raw))
    one_line_exit_2(capsys, ["benchmark", str(in_tmp / "bad.yaml"), "--out-dir",
                             str(in_tmp / "out"), "--quiet"], needle)
    assert not (in_tmp / "out").exists()


# --- other libraries' files ----------------------------------------------------------------------

@pytest.mark.filterwarnings("ignore::torch.jit.TracerWarning")  # SB3 checks its arguments
def test_an_sb3_policy_traced_with_its_vecnormalize_is_the_run_folder_bit_for_bit(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    run_dir = SHIPPED_DIR / "contact_ppo" / "1"
    model = PPO.load(run_dir / "best_model.zip", device="cpu")

    class Mean(torch.nn.Module):
        def __init__(self, policy: torch.nn.Module) -> None:
            super().__init__()
            self.policy = policy

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            return self.policy(obs, deterministic=True)[0]

    torch.jit.trace(Mean(model.policy).eval(), torch.zeros(2, 11)).save(str(tmp_path / "p.pt"))
    shutil.copy(run_dir / "best_vecnormalize.pkl", tmp_path / "stats.pkl")
    # SB3's PPO predicts the unclipped mean and clips it to the action space
    outside.write_sidecar(tmp_path / "p.yaml", "contact", "clip", vecnormalize="stats.pkl")
    _, exported, _ = controller_factory(str(tmp_path / "p.pt"))
    _, run_factory, _ = controller_factory(str(run_dir))
    for a, b in zip(*(rollout_batched("contact", f, "randomized", [1, 2], env_overrides=SHORT)
                      for f in (exported, run_factory)), strict=True):
        assert a.signals["u"].tobytes() == b.signals["u"].tobytes()


EXAMPLE = Path(__file__).resolve().parents[1] / "examples"


def test_the_examples_exported_files_agree_and_load_from_the_benchmark_config(monkeypatch):
    pytest.importorskip("onnxruntime")
    nominal = ContactNominal(1.0, 1.0, 100.0, 1e-3)
    obs = np.random.default_rng(3).normal(size=(32, 11)).astype(np.float32)
    acts = {f: outside.load_policy_file(EXAMPLE / "contact_cleanrl_ppo" / f).factory()(
        nominal, 32).act(obs) for f in ("policy.pt", "policy.pt2", "policy.onnx")}
    assert acts["policy.pt"].tobytes() == acts["policy.pt2"].tobytes()
    np.testing.assert_allclose(acts["policy.onnx"], acts["policy.pt"], rtol=0, atol=1e-5)
    monkeypatch.chdir(EXAMPLE)
    monkeypatch.setattr(sys, "path", list(sys.path))
    try:
        cfg = resolve(yaml.safe_load((EXAMPLE / "outside_benchmark.yaml").read_text()),
                      base=EXAMPLE)
    finally:
        sys.modules.pop("pid_policy", None)
    assert [e["kind"] for e in cfg["entries"]] == ["policy", "policy", "policy", "baseline"]


@pytest.mark.slow
def test_the_example_trains_exports_and_checks_its_files(tmp_path):
    import subprocess

    out = tmp_path / "ppo"
    p = subprocess.run([sys.executable, str(EXAMPLE / "cleanrl_ppo_contact.py"),
                        "--total-steps", "16384", "--out", str(out)], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert sorted(f.name for f in out.iterdir()) == [
        "policy.onnx", "policy.pt", "policy.pt2", "policy.yaml", "training.json"]
    compute = json.loads((out / "training.json").read_text())
    assert compute["env_steps"] == 16384 and compute["train_seed"] == 1
    assert controller_factory(str(out / "policy.onnx"))[0] == "contact"
