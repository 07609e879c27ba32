"""Controllers trained by any library, scored like the SMC: a ``module:callable`` reference or an
exported policy file (TorchScript ``.pt``, ``torch.export`` ``.pt2`` or ONNX ``.onnx``) with a
YAML sidecar.

**The protocol** (``smc_gym.baselines.protocol.Controller``). ``callable(nominal, num_envs)``
returns an object with

* ``act(obs) -> actions``: ``obs`` float32 of shape ``(num_envs, obs_dim)`` (the task's
  documented layout), actions of shape ``(num_envs, act_dim)``, finite, in [-1, 1];
* ``reset(mask=None)``: forget the state of the envs in ``mask`` (a bool array of shape
  ``(num_envs,)``; ``None`` = all), called before each episode;
* ``diagnostics() -> dict[str, array (num_envs,)]`` (optional): internal signals recorded with
  the trajectory, under names that are not the task's signals.

``nominal`` is the task's nominal model (``env.unwrapped.nominal``: the parameters a controller
may know; never the sampled true ones). Every returned object is wrapped in
:class:`CheckedController`, which checks each call and raises :class:`OutsidePolicyError` (one
line, naming the step, the env and the value) instead of letting a bad action into the env.

**Policy files.** A file holds the deterministic policy network: ``forward(obs) -> action``, or
for a recurrent policy ``forward(obs, *state) -> (action, *state)`` with every state tensor
batch-first, ``(num_envs, *shape)``, zero at the start of each episode. Beside it,
``<stem>.yaml`` (``policy.onnx`` -> ``policy.yaml``) says how to use it::

    task: contact              # required: the task it was trained on
    output: clip               # required: action (already in [-1, 1]), clip or tanh
    obs_norm:                  # optional: z = clip((obs - mean) / std, -clip, clip)
      mean: [...]              #   obs_dim numbers
      std: [...]               #   obs_dim numbers > 0
      clip: 10.0               #   optional
    # or obs_norm: {vecnormalize: vecnormalize.pkl}   (SB3 VecNormalize statistics)
    state: [[64], [64]]        # optional: per-env shapes of a recurrent policy's state
    scenario: randomized       # optional: its training scenario (``smc-gym evaluate``'s default)
    description: ...           # optional, free text

``.pt`` / ``.pth`` / ``.ts`` files are read with ``torch.jit.load`` (TorchScript), ``.pt2`` files
with ``torch.export.load`` (an ATen graph and its weights); a pickled module or a state dict
saved with ``torch.save`` is refused (unpickling runs code from the file, and a state dict has
no network). ``.onnx`` files run on onnxruntime's CPU provider with one thread. A VecNormalize
pickle is read without stable-baselines3 and without running code from it: only numpy arrays
and plain records are rebuilt.

torch and onnxruntime are imported only when a file of theirs is loaded.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import pickle
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import yaml

from smc_gym.baselines.protocol import Controller, as_mask
from smc_gym.config import ConfigError, suggest
from smc_gym.tasks import TASK_SPECS

#: file suffix -> format
POLICY_SUFFIXES = {".pt": "torchscript", ".pth": "torchscript", ".ts": "torchscript",
                   ".pt2": "torch.export", ".onnx": "onnx"}
#: what the network's output is: the action itself (checked to be in [-1, 1]), or a value to
#: clip (SB3's PPO mean) or to squash with tanh (SAC's pre-tanh mean)
OUTPUTS = ("action", "clip", "tanh")
#: ``module:callable``: dotted Python names on both sides
CALLABLE_RE = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")
#: a reference pinned to the content it was resolved from (benchmark cells are keyed by it)
PIN = "#sha256="

SIDECAR_SCHEMA: dict[str, Any] = {
    "type": "object", "additionalProperties": False, "required": ["task", "output"],
    "properties": {
        "task": {"enum": list(TASK_SPECS)},
        "output": {"enum": list(OUTPUTS)},
        "obs_norm": {"type": "object", "additionalProperties": False, "properties": {
            "mean": {"type": "array", "items": {"type": "number"}},
            "std": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}},
            "clip": {"type": "number", "exclusiveMinimum": 0},
            "vecnormalize": {"type": "string", "minLength": 1}}},
        "state": {"type": "array", "maxItems": 16, "items": {
            "type": "array", "minItems": 1, "maxItems": 4,
            "items": {"type": "integer", "minimum": 1, "maximum": 65536}}},
        "scenario": {"type": "string", "minLength": 1},
        "description": {"type": "string"},
    },
}


class OutsidePolicyError(ConfigError):
    """An outside policy, its file, its sidecar or one of its outputs is not what the protocol
    accepts (the message is one line)."""


#: a line that already names its exception (``RuntimeError: mat1 and mat2 ...``): TorchScript
#: puts the original error's own type and message on the last line of the one it raises
_NAMED_LINE = re.compile(r"(?:[A-Za-z_][\w.]*\.)?[A-Za-z_]\w*(?:Error|Exception|Warning): ")


def _brief(exc: BaseException) -> str:
    """One line of an exception: the last non-empty line (TorchScript puts the cause last),
    prefixed with the exception's type unless the line names one already."""
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    if not lines:
        return type(exc).__name__
    last = lines[-1]
    return last if _NAMED_LINE.match(last) else f"{type(exc).__name__}: {last}"


@cache
def task_dims(task: str) -> tuple[int, int]:
    """``(obs_dim, act_dim)`` of a task's env."""
    import gymnasium as gym

    import smc_gym  # noqa: F401 - registers the envs

    env = gym.make(TASK_SPECS[task].env_id)
    try:
        return int(env.observation_space.shape[0]), int(env.action_space.shape[0])
    finally:
        env.close()


# --- references ----------------------------------------------------------------------------------

def is_callable_ref(ref: str) -> bool:
    """Whether ``ref`` (without a pin) is written as ``module:callable``."""
    return bool(CALLABLE_RE.fullmatch(split_pin(ref)[0]))


def is_file_ref(ref: str) -> bool:
    """Whether ``ref`` (without a pin) names a policy file by its suffix."""
    return Path(split_pin(ref)[0]).suffix.lower() in POLICY_SUFFIXES


def split_pin(ref: str) -> tuple[str, str | None]:
    """``("policy.onnx", "ab12...")`` of ``"policy.onnx#sha256=ab12..."``; no pin: ``None``."""
    head, sep, digest = ref.rpartition(PIN)
    if not sep:
        return ref, None
    if not re.fullmatch(r"[0-9a-f]{16,64}", digest):
        raise OutsidePolicyError(f"{ref!r}: a pin {PIN}<digest> needs 16 to 64 lowercase hex "
                                 f"digits")
    return head, digest


def _digest(paths: Sequence[Path]) -> str:
    h = hashlib.sha256()
    for p in paths:
        data = p.read_bytes()
        h.update(f"{p.name}:{len(data)}:".encode())
        h.update(data)
    return h.hexdigest()[:16]


def _check_pin(ref: str, pin: str | None, paths: Sequence[Path]) -> str:
    got = _digest(paths)
    if pin is not None and not got.startswith(pin) and not pin.startswith(got):
        raise OutsidePolicyError(f"{ref!r} changed since it was pinned (sha256 {got}, pinned "
                                 f"{pin}); load the benchmark config again")
    return got


# --- the checked protocol ------------------------------------------------------------------------

def _step_text(step: int, control_dt: float) -> str:
    return f"step {step} (t = {step * control_dt:.6g} s)"


def check_actions(raw: Any, label: str, num_envs: int, act_dim: int, steps: np.ndarray,
                  control_dt: float, bounded: bool) -> np.ndarray:
    """``raw`` as float64 ``(num_envs, act_dim)`` if it is finite (and in [-1, 1] when
    ``bounded``); :class:`OutsidePolicyError` naming the step, the env and the value if not."""
    try:
        a = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise OutsidePolicyError(f"{label} returned actions that are not numbers "
                                 f"({type(raw).__name__}: {_brief(exc)}) at "
                                 f"{_step_text(int(steps.max(initial=0)), control_dt)}") from None
    if a.shape != (num_envs, act_dim):
        raise OutsidePolicyError(f"{label} returned actions of shape {a.shape} at "
                                 f"{_step_text(int(steps.max(initial=0)), control_dt)}; the "
                                 f"protocol asks for (num_envs, act_dim) = "
                                 f"({num_envs}, {act_dim})")
    bad = ~np.isfinite(a)
    what, hint = "a non-finite action", ""
    if not bad.any() and bounded:
        bad = np.abs(a) > 1.0
        what = "an action outside [-1, 1]"
        hint = "; clip it in act, or set output: clip (or tanh) in a file policy's sidecar"
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        raise OutsidePolicyError(f"{label} gave {what} ({float(a[i, j])!r}) at "
                                 f"{_step_text(int(steps[i]), control_dt)} in env {i} of "
                                 f"{num_envs}, action entry {j}{hint}")
    return a


class CheckedController:
    """An outside controller behind the checks of the protocol: actions of shape
    ``(num_envs, act_dim)``, finite and in [-1, 1]; diagnostics of shape ``(num_envs,)`` under
    names that are not the task's signals (a diagnostic named ``x`` would replace the recorded
    position that the metrics read). Exceptions raised by the controller become one-line
    :class:`OutsidePolicyError` naming the call and the step."""

    def __init__(self, inner: Any, label: str, task: str, num_envs: int,
                 control_dt: float) -> None:
        for name in ("act", "reset"):
            if not callable(getattr(inner, name, None)):
                raise OutsidePolicyError(
                    f"{label} returned a {type(inner).__name__} without an {name}() method; "
                    f"the protocol asks for act(obs) -> (num_envs, act_dim) actions in "
                    f"[-1, 1], reset(mask=None) and optionally diagnostics()")
        diag = getattr(inner, "diagnostics", None)
        if diag is not None and not callable(diag):
            raise OutsidePolicyError(f"{label}: diagnostics must be a method returning a dict "
                                     f"of (num_envs,) arrays")
        self.inner, self.label, self.task, self.num_envs = inner, label, task, num_envs
        self.control_dt = control_dt
        self.obs_dim, self.act_dim = task_dims(task)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._signals = set(TASK_SPECS[task].signals)

    def _call(self, what: str, fn: Callable[..., Any], *args: Any) -> Any:
        try:
            return fn(*args)
        except OutsidePolicyError:
            raise
        except Exception as exc:
            step = _step_text(int(self._steps.max(initial=0)), self.control_dt)
            raise OutsidePolicyError(f"{self.label}: {what} raised {_brief(exc)} at "
                                     f"{step}") from exc

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = as_mask(mask, self.num_envs)
        self._steps[m] = 0
        self._call("reset", self.inner.reset, None if mask is None else m.copy())

    def act(self, obs: np.ndarray) -> np.ndarray:
        # a copy: a controller that normalises in place must not touch the env's buffers
        raw = self._call("act", self.inner.act, np.array(obs, dtype=np.float32, copy=True))
        a = check_actions(raw, self.label, self.num_envs, self.act_dim, self._steps,
                          self.control_dt, bounded=True)
        self._steps += 1
        return a

    def diagnostics(self) -> dict[str, np.ndarray]:
        fn = getattr(self.inner, "diagnostics", None)
        if fn is None:
            return {}
        out = self._call("diagnostics", fn)
        if not isinstance(out, dict):
            raise OutsidePolicyError(f"{self.label}: diagnostics() returned a "
                                     f"{type(out).__name__}; expected a dict of (num_envs,) "
                                     f"arrays")
        clean = {}
        for k, v in out.items():
            if not isinstance(k, str) or k in self._signals:
                raise OutsidePolicyError(
                    f"{self.label}: diagnostic name {k!r} is not accepted (a string that is "
                    f"not one of the task's signals: {', '.join(sorted(self._signals))})")
            try:
                arr = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError):
                arr = np.empty(0)
            if arr.shape != (self.num_envs,):
                raise OutsidePolicyError(f"{self.label}: diagnostic {k!r} has shape "
                                         f"{arr.shape}; expected ({self.num_envs},)")
            clean[k] = arr
        return clean


# --- module:callable -----------------------------------------------------------------------------

def _import(module: str, ref: str) -> Any:
    """``module`` imported from ``sys.path`` or, failing that, the working directory (the
    ``smc-gym`` script's ``sys.path`` does not hold it; appended, so a file in the working
    directory never shadows an installed package)."""
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and module.startswith(exc.name):
            raise OutsidePolicyError(f"{ref!r}: cannot import module {exc.name!r} (not on "
                                     f"sys.path nor in the working directory {cwd!r})"
                                     f"{_moved_hint(module, exc.name, ref)}") from None
        raise OutsidePolicyError(f"{ref!r}: importing module {module!r} raised "
                                 f"{_brief(exc)}") from None
    except Exception as exc:
        raise OutsidePolicyError(f"{ref!r}: importing module {module!r} raised "
                                 f"{_brief(exc)}") from None


#: top-level packages of smc-gym before they moved under ``smc_gym`` (``import baselines``,
#: ``from agents.learning import ...``); smc-gym installs no package of these names
MOVED = ("baselines", "agents")


def _moved_hint(module: str, missing: str, ref: str) -> str:
    """``; baselines/ and agents/ install as smc_gym.baselines and smc_gym.agents: write
    'smc_gym.baselines.contact:...'`` for a reference in the old names, else ``""``.

    Only when the old top-level package itself is missing, or the new name exists: a user's
    own ``agents`` package that lacks a submodule gets the plain error."""
    root = module.partition(".")[0]
    if root not in MOVED:
        return ""
    new_module = f"smc_gym.{module}"
    try:
        exists = importlib.util.find_spec(new_module) is not None
    except (ImportError, ValueError):
        exists = False
    if missing != root and not exists:
        return ""
    moved = (f"; smc-gym's {root}/ installs as smc_gym.{root} (the old top-level name "
             f"{root!r} is gone)")
    if exists:
        return f"{moved}: write {'smc_gym.' + split_pin(ref)[0]!r}"
    return f"{moved}, but there is no module {new_module!r} either"


def resolve_callable(ref: str) -> tuple[Callable[..., Any], list[Path]]:
    """The callable of ``module:callable`` and the source file(s) its pin covers."""
    name, _ = split_pin(ref)
    if not CALLABLE_RE.fullmatch(name):
        raise OutsidePolicyError(f"{ref!r} is not written as module:callable (dotted Python "
                                 f"names, e.g. my_policies:make_controller)")
    module_name, _, attr = name.partition(":")
    obj: Any = _import(module_name, ref)
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise OutsidePolicyError(f"{ref!r}: module {module_name!r} has no attribute "
                                     f"{attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise OutsidePolicyError(f"{ref!r}: {attr!r} is a {type(obj).__name__}, not a callable "
                                 f"(nominal, num_envs) -> controller")
    spec = importlib.util.find_spec(module_name)
    origin = Path(spec.origin) if spec and spec.origin and spec.has_location else None
    return obj, [origin] if origin and origin.is_file() else []


def pin_callable(ref: str) -> str:
    """``module:callable#sha256=<digest of the module's source file>`` (unpinned if the module
    has no source file)."""
    name, _ = split_pin(ref)
    _, sources = resolve_callable(ref)
    return f"{name}{PIN}{_digest(sources)}" if sources else name


def callable_factory(ref: str, task: str) -> tuple[str, Callable[[Any, int], Controller], str]:
    """``(task, factory(nominal, num_envs), label)`` of a ``module:callable`` reference."""
    name, pin = split_pin(ref)
    fn, sources = resolve_callable(ref)
    if pin is not None and sources:
        _check_pin(name, pin, sources)

    def factory(nominal: Any, num_envs: int) -> Controller:
        try:
            inner = fn(nominal, num_envs)
        except Exception as exc:
            raise OutsidePolicyError(f"{name}(nominal, {num_envs}) raised "
                                     f"{_brief(exc)}") from exc
        return CheckedController(inner, name, task, num_envs, float(nominal.control_dt))

    factory.label = name  # type: ignore[attr-defined]
    return task, factory, name


# --- observation normalisation -------------------------------------------------------------------

@dataclass(frozen=True)
class ObsNorm:
    """``z = clip((obs - mean) / std, -clip, clip)`` in float64, then float32: the arithmetic
    of SB3's ``VecNormalize.normalize_obs`` (with ``std = sqrt(var + epsilon)``), so statistics
    taken from one give the same network input bit for bit."""

    mean: np.ndarray
    std: np.ndarray
    clip: float | None = None

    def apply(self, obs: np.ndarray) -> np.ndarray:
        z = (obs - self.mean) / self.std
        if self.clip is not None:
            z = np.clip(z, -self.clip, self.clip)
        return z.astype(np.float32)


class _Record:
    """What a refused class of a pickle becomes: its state, and nothing it could run."""

    origin = ""

    def __new__(cls, *args: Any, **kwargs: Any) -> _Record:
        return object.__new__(cls)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def __setstate__(self, state: Any) -> None:
        if (isinstance(state, tuple) and len(state) == 2
                and all(isinstance(x, dict | None) for x in state)):  # (dict, slots)
            state = {**(state[0] or {}), **(state[1] or {})}
        if isinstance(state, dict):
            self.__dict__.update({str(k): v for k, v in state.items()})
        else:  # a generator's or an extension type's state: kept, never used
            self.__dict__["_state"] = state


class _StatsUnpickler(pickle.Unpickler):
    """Rebuilds numpy arrays and, for the classes of SB3, gymnasium and numpy's random
    generators, inert :class:`_Record` objects; any other global is refused. So a
    VecNormalize file is read without stable-baselines3 and without running its code."""

    _NUMPY = {("numpy", "dtype"), ("numpy", "ndarray"),
              ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
              ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
              ("collections", "OrderedDict")}
    _RECORDS = ("stable_baselines3.", "sb3_contrib.", "gymnasium.", "gym.", "numpy.random.")
    _records: dict[str, type] = {}

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in self._NUMPY:
            return super().find_class(module, name)
        if module.startswith(self._RECORDS):
            key = f"{module}.{name}"
            if key not in self._records:
                self._records[key] = type(name, (_Record,), {"origin": key})
            return self._records[key]
        raise pickle.UnpicklingError(f"refused global {module}.{name}")


def read_vecnormalize(path: Path) -> ObsNorm | None:
    """The observation statistics of an SB3 ``VecNormalize`` pickle (``None`` if it does not
    normalise observations)."""
    try:
        with path.open("rb") as f:
            obj = _StatsUnpickler(f).load()
    except FileNotFoundError:
        raise OutsidePolicyError(f"VecNormalize file {str(path)!r} does not exist") from None
    except Exception as exc:
        raise OutsidePolicyError(f"cannot read VecNormalize file {str(path)!r}: "
                                 f"{_brief(exc)}") from None
    if not getattr(obj, "origin", "").endswith(".VecNormalize"):
        raise OutsidePolicyError(f"{str(path)!r} is not a VecNormalize pickle (found "
                                 f"{getattr(obj, 'origin', '') or type(obj).__name__})")
    if not getattr(obj, "norm_obs", True):
        return None
    rms = getattr(obj, "obs_rms", None)
    mean, var = getattr(rms, "mean", None), getattr(rms, "var", None)
    if not isinstance(mean, np.ndarray) or not isinstance(var, np.ndarray):
        raise OutsidePolicyError(f"{str(path)!r}: VecNormalize without array observation "
                                 f"statistics (dict observations are not supported)")
    eps = float(getattr(obj, "epsilon", 1e-8))
    clip = getattr(obj, "clip_obs", None)
    return ObsNorm(mean.astype(np.float64), np.sqrt(var.astype(np.float64) + eps),
                   None if clip is None else float(clip))


# --- the sidecar ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Sidecar:
    """What a policy file needs beside its weights (the module docstring has the format)."""

    path: Path
    task: str
    output: str
    obs_norm: ObsNorm | None
    state: tuple[tuple[int, ...], ...]
    scenario: str | None
    #: files the policy's content digest covers besides the model (the VecNormalize pickle)
    extra_files: tuple[Path, ...] = ()


def sidecar_path(model: str | Path) -> Path:
    """``policy.yaml`` beside ``policy.onnx``."""
    return Path(model).with_suffix(".yaml")


def _schema_error(raw: Any, where: str) -> None:
    """The first schema error as one line, in the words of the run config's errors."""
    validator = jsonschema.Draft202012Validator(SIDECAR_SCHEMA)
    errors = sorted(validator.iter_errors(raw), key=lambda e: (len(e.absolute_path), e.path))
    if not errors:
        return
    e = errors[0]
    key = ".".join(str(p) for p in e.absolute_path)
    at = f"{key}: " if key else ""
    if e.validator == "additionalProperties":
        accepted = sorted(e.schema.get("properties", {}))
        extra = sorted(set(e.instance) - set(accepted), key=str)[0]
        name = f"{key}.{extra}" if key else str(extra)
        hint = suggest(name, [f"{key}.{a}" if key else a for a in accepted])
        msg = f"unknown key {name!r}{hint}; accepted: {', '.join(accepted)}"
    elif e.validator == "enum":
        msg = f"{at}{e.instance!r} is not accepted; accepted: " \
              f"{', '.join(map(str, e.validator_value))}"
    else:
        msg = f"{at}{e.message}"
    raise OutsidePolicyError(f"{where}: {msg}")


def read_sidecar(path: str | Path) -> Sidecar:
    """Read and check a sidecar (one-line :class:`OutsidePolicyError` naming the file)."""
    p = Path(path)
    where = f"sidecar {str(p)!r}"
    if not p.is_file():
        raise OutsidePolicyError(f"{where} does not exist; a policy file needs a sidecar "
                                 f"<stem>.yaml beside it with at least task and output "
                                 f"(docs/outside_policies.md)")
    try:
        raw = yaml.safe_load(p.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise OutsidePolicyError(f"cannot read {where}: {exc}") from None
    except yaml.YAMLError as exc:
        raise OutsidePolicyError(f"{where}: not valid YAML: {str(exc).splitlines()[0]}"
                                 ) from None
    if not isinstance(raw, dict):
        raise OutsidePolicyError(f"{where} must be a YAML mapping with task and output, got "
                                 f"{type(raw).__name__}")
    _schema_error(raw, where)
    task = raw["task"]
    obs_dim, _ = task_dims(task)
    norm, extra = None, ()
    spec = raw.get("obs_norm")
    if spec is not None:
        keys = set(spec)
        if keys == {"vecnormalize"}:
            vn = Path(spec["vecnormalize"])
            vn = vn if vn.is_absolute() else p.parent / vn
            norm, extra = read_vecnormalize(vn), (vn,)
        elif {"mean", "std"} <= keys and "vecnormalize" not in keys:
            mean = np.asarray(spec["mean"], dtype=np.float64)
            std = np.asarray(spec["std"], dtype=np.float64)
            for name, arr in (("mean", mean), ("std", std)):
                if arr.shape != (obs_dim,):
                    raise OutsidePolicyError(f"{where}: obs_norm.{name} has {arr.size} "
                                             f"numbers; task {task} has obs_dim {obs_dim}")
                if not np.isfinite(arr).all():
                    raise OutsidePolicyError(f"{where}: obs_norm.{name} must be finite")
            clip = spec.get("clip")
            if clip is not None and not np.isfinite(clip):
                raise OutsidePolicyError(f"{where}: obs_norm.clip must be finite")
            norm = ObsNorm(mean, std, None if clip is None else float(clip))
        else:
            raise OutsidePolicyError(f"{where}: obs_norm needs mean and std (and optionally "
                                     f"clip), or vecnormalize alone; got "
                                     f"{', '.join(sorted(keys)) or 'nothing'}")
    if norm is not None and norm.mean.shape != (obs_dim,):
        raise OutsidePolicyError(f"{where}: the VecNormalize statistics have "
                                 f"{norm.mean.size} entries; task {task} has obs_dim {obs_dim}")
    scenario = raw.get("scenario")
    if scenario is not None and scenario not in TASK_SPECS[task].scenarios.names():
        raise OutsidePolicyError(f"{where}: unknown {task} scenario {scenario!r}; accepted: "
                                 f"{', '.join(TASK_SPECS[task].scenarios.names())}")
    state = tuple(tuple(s) for s in raw.get("state", []))
    return Sidecar(p, task, raw["output"], norm, state, scenario, extra)


def write_sidecar(path: str | Path, task: str, output: str,
                  obs_mean: Sequence[float] | None = None, obs_std: Sequence[float] | None = None,
                  clip: float | None = None, vecnormalize: str | None = None,
                  state: Sequence[Sequence[int]] = (), scenario: str | None = None,
                  description: str | None = None) -> Path:
    """Write a sidecar and read it back through :func:`read_sidecar` (so what is written is
    what loads); floats are written with ``repr`` precision, so statistics round-trip exactly.
    """
    raw: dict[str, Any] = {"task": task, "output": output}
    if vecnormalize is not None:
        raw["obs_norm"] = {"vecnormalize": str(vecnormalize)}
    elif obs_mean is not None or obs_std is not None:
        raw["obs_norm"] = {"mean": [float(x) for x in np.asarray(obs_mean).ravel()],
                           "std": [float(x) for x in np.asarray(obs_std).ravel()]}
        if clip is not None:
            raw["obs_norm"]["clip"] = float(clip)
    if state:
        raw["state"] = [[int(d) for d in s] for s in state]
    if scenario is not None:
        raw["scenario"] = scenario
    if description is not None:
        raw["description"] = description
    p = Path(path)
    from smc_gym.agents.core.io import atomic_write_bytes

    text = yaml.safe_dump(raw, sort_keys=False)
    atomic_write_bytes(p, lambda tmp: Path(tmp).write_text(text))
    read_sidecar(p)
    return p


# --- the runners ---------------------------------------------------------------------------------

def _import_torch(path: Path) -> Any:
    try:
        import torch
    except ImportError:
        raise OutsidePolicyError(f"{str(path)!r}: torch policy files need torch: pip install "
                                 f"'smc-gym[rl]' (or export the policy to ONNX)") from None
    return torch


class _Torch:
    """A torch policy on CPU: ``(obs, *state) -> (action, *state)``."""

    torch: Any
    module: Any

    def __call__(self, obs: np.ndarray, state: list[np.ndarray]) -> tuple[Any, list[Any]]:
        t = self.torch
        with t.inference_mode():
            out = self.module(t.from_numpy(obs), *(t.from_numpy(s) for s in state))
        if state:
            if not isinstance(out, tuple | list) or len(out) != 1 + len(state):
                raise TypeError(f"a recurrent policy returns (action, *state) with "
                                f"{1 + len(state)} tensors, got {type(out).__name__}")
            return _np(out[0]), [_np(s) for s in out[1:]]
        if not isinstance(out, t.Tensor):
            raise TypeError(f"forward(obs) must return the action tensor, got "
                            f"{type(out).__name__}")
        return _np(out), []


class _TorchScript(_Torch):
    """A TorchScript file (``torch.jit.script(module).save(path)`` or ``torch.jit.trace``)."""

    def __init__(self, path: Path) -> None:
        self.torch = _import_torch(path)
        try:
            self.module = self.torch.jit.load(str(path), map_location="cpu")
        except Exception as exc:
            raise OutsidePolicyError(_explain_torch_file(path, exc)) from None
        self.module.eval()


class _TorchExport(_Torch):
    """A ``torch.export`` program (``torch.export.save(torch.export.export(...), path)``):
    an ATen graph and its weights, no Python code."""

    def __init__(self, path: Path) -> None:
        self.torch = _import_torch(path)
        if not path.is_file():
            raise OutsidePolicyError(f"policy file {str(path)!r} does not exist")
        try:
            self.module = self.torch.export.load(str(path)).module()
        except Exception as exc:
            raise OutsidePolicyError(f"cannot load torch.export file {str(path)!r}: "
                                     f"{_brief(exc)}; write it with torch.export.save") from None


def _np(x: Any) -> Any:
    return x.detach().cpu().numpy() if hasattr(x, "detach") else x


def _explain_torch_file(path: Path, exc: Exception) -> str:
    """Why a ``.pt`` file is not TorchScript, without unpickling it."""
    import zipfile

    where = f"{str(path)!r}"
    if not path.is_file():
        return f"policy file {where} does not exist"
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
    except (zipfile.BadZipFile, OSError):
        return (f"{where} is not a TorchScript file ({_brief(exc)}); save the policy with "
                f"torch.jit.script(module).save(path) or export it to ONNX")
    if any(n.endswith("/data.pkl") for n in names) and not any("/code/" in n for n in names):
        return (f"{where} was written by torch.save (a pickled module or a state dict), not "
                f"TorchScript: unpickling it would run code from the file and a state dict "
                f"has no network, so it is refused; save the policy with "
                f"torch.jit.script(module).save(path) (or torch.jit.trace) or export it to ONNX")
    return f"cannot load TorchScript file {where}: {_brief(exc)}"


class _Onnx:
    """An ONNX graph on onnxruntime's CPU provider, one thread (the same numbers on every
    machine): inputs ``(obs, *state)``, outputs ``(action, *state, ...)``."""

    def __init__(self, path: Path, n_state: int, obs_dim: int) -> None:
        try:
            import onnxruntime as ort
        except ImportError:
            raise OutsidePolicyError(f"{str(path)!r}: ONNX files need onnxruntime: pip "
                                     f"install 'smc-gym[onnx]'") from None
        if not path.is_file():
            raise OutsidePolicyError(f"policy file {str(path)!r} does not exist")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        opts.log_severity_level = 3
        try:
            self.session = ort.InferenceSession(str(path), opts,
                                                providers=["CPUExecutionProvider"])
        except Exception as exc:
            hint = ""
            if "external data" in str(exc).lower():
                hint = (f"; the graph keeps its weights in a separate file (torch.onnx.export "
                        f"writes {path.name + '.data'!r}): keep it beside the model under the "
                        f"name it was written with")
            raise OutsidePolicyError(f"cannot load ONNX file {str(path)!r}: {_brief(exc)}"
                                     f"{hint}") from None
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        where = f"ONNX file {str(path)!r}"
        if len(inputs) != 1 + n_state:
            raise OutsidePolicyError(f"{where} has {len(inputs)} inputs; the sidecar's state "
                                     f"asks for {1 + n_state} (obs, then each state tensor)")
        if len(outputs) < 1 + n_state:
            raise OutsidePolicyError(f"{where} has {len(outputs)} outputs; expected the action "
                                     f"then {n_state} state tensors")
        for i in inputs:
            if i.type != "tensor(float)":
                raise OutsidePolicyError(f"{where}: input {i.name!r} is {i.type}; inputs must "
                                         f"be float32 tensors")
        shape = inputs[0].shape
        if len(shape) != 2 or (isinstance(shape[1], int) and shape[1] != obs_dim):
            raise OutsidePolicyError(f"{where}: input {inputs[0].name!r} has shape {shape}; "
                                     f"expected (batch, {obs_dim})")
        if isinstance(shape[0], int):
            raise OutsidePolicyError(f"{where}: input {inputs[0].name!r} has a fixed batch size "
                                     f"{shape[0]}; export it with a dynamic batch axis "
                                     f"(dynamic_axes or dynamic_shapes)")
        self.inputs = [i.name for i in inputs]
        self.outputs = [o.name for o in outputs[:1 + n_state]]

    def __call__(self, obs: np.ndarray, state: list[np.ndarray]) -> tuple[Any, list[Any]]:
        out = self.session.run(self.outputs, dict(zip(self.inputs, [obs, *state])))
        return out[0], list(out[1:])


# --- policy files --------------------------------------------------------------------------------

class FilePolicyController:
    """A policy file as a batched controller: normalise, run, check, map the output."""

    def __init__(self, policy: PolicyFile, num_envs: int, control_dt: float) -> None:
        self.policy, self.num_envs, self.control_dt = policy, num_envs, control_dt
        self.task = policy.sidecar.task
        self.obs_dim, self.act_dim = task_dims(self.task)
        self.state = [np.zeros((num_envs, *s), dtype=np.float32) for s in policy.sidecar.state]
        self._steps = np.zeros(num_envs, dtype=np.int64)

    def reset(self, mask: np.ndarray | None = None) -> None:
        m = as_mask(mask, self.num_envs)
        for s in self.state:
            s[m] = 0.0
        self._steps[m] = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs)
        if o.shape != (self.num_envs, self.obs_dim):
            raise OutsidePolicyError(f"{self.policy.label}: observations of shape {o.shape}; "
                                     f"expected ({self.num_envs}, {self.obs_dim})")
        norm = self.policy.sidecar.obs_norm
        z = norm.apply(o) if norm is not None else o.astype(np.float32)
        try:
            raw, state = self.policy.runner(np.ascontiguousarray(z), self.state)
        except OutsidePolicyError:
            raise
        except Exception as exc:
            raise OutsidePolicyError(
                f"{self.policy.label} failed at "
                f"{_step_text(int(self._steps.max(initial=0)), self.control_dt)} on "
                f"observations of shape {z.shape}: {_brief(exc)}; a {self.task} policy takes "
                f"float32 observations of shape (batch, {self.obs_dim})") from None
        output = self.policy.sidecar.output
        a = check_actions(raw, self.policy.label, self.num_envs, self.act_dim, self._steps,
                          self.control_dt, bounded=output == "action")
        new_state = []
        for s, got in zip(self.state, state):
            g = np.asarray(got, dtype=np.float32)
            if g.shape != s.shape or not np.isfinite(g).all():
                raise OutsidePolicyError(
                    f"{self.policy.label} returned a state of shape {g.shape} (finite: "
                    f"{bool(np.isfinite(g).all())}) at "
                    f"{_step_text(int(self._steps.max(initial=0)), self.control_dt)}; "
                    f"expected finite {s.shape}")
            new_state.append(np.ascontiguousarray(g))
        self.state = new_state
        self._steps += 1
        if output == "clip":
            return np.clip(a, -1.0, 1.0)
        if output == "tanh":
            return np.tanh(a)
        return a

    def diagnostics(self) -> dict[str, np.ndarray]:
        return {}


@dataclass
class PolicyFile:
    """A loaded policy file with its sidecar; :meth:`factory` makes controllers of it."""

    path: Path
    label: str
    sidecar: Sidecar
    runner: Callable[[np.ndarray, list[np.ndarray]], tuple[Any, list[Any]]]
    digest: str

    @property
    def task(self) -> str:
        return self.sidecar.task

    def factory(self) -> Callable[[Any, int], Controller]:
        def factory(nominal: Any, num_envs: int) -> Controller:
            return FilePolicyController(self, num_envs, float(nominal.control_dt))

        factory.label = self.label  # type: ignore[attr-defined]
        factory.scenario = self.sidecar.scenario  # type: ignore[attr-defined]
        return factory

    @property
    def pinned(self) -> str:
        """The absolute path with its content digest: what a benchmark cell is keyed by."""
        return f"{self.path.resolve()}{PIN}{self.digest}"


def load_policy_file(ref: str | Path, task: str | None = None,
                     label: str | None = None) -> PolicyFile:
    """Load a policy file and its sidecar and probe it once (two zero observations, twice:
    the same actions, finite, of the task's shape); every failure is one line."""
    text = str(ref)
    name, pin = split_pin(text)
    path = Path(name)
    fmt = POLICY_SUFFIXES.get(path.suffix.lower())
    if fmt is None:
        raise OutsidePolicyError(f"{name!r} is not a policy file; accepted suffixes: "
                                 f"{', '.join(POLICY_SUFFIXES)}")
    if not path.is_file():
        raise OutsidePolicyError(f"policy file {name!r} does not exist")
    side = read_sidecar(sidecar_path(path))
    if task is not None and task != side.task:
        raise OutsidePolicyError(f"{name!r} is a {side.task} policy (its sidecar says task: "
                                 f"{side.task}), not {task}")
    obs_dim, _ = task_dims(side.task)
    files = [path, side.path, *side.extra_files]
    data = Path(f"{path}.data")  # ONNX external weights, read by onnxruntime from beside it
    if fmt == "onnx" and data.is_file():
        files.append(data)
    digest = _check_pin(name, pin, files)
    runner: Any = {"torchscript": _TorchScript, "torch.export": _TorchExport}[fmt](path) \
        if fmt != "onnx" else _Onnx(path, len(side.state), obs_dim)
    policy = PolicyFile(path, label or name, side, runner, digest)
    _probe(policy)
    return policy


def _probe(policy: PolicyFile) -> None:
    ctrl = FilePolicyController(policy, 2, 0.0)
    obs = np.zeros((2, ctrl.obs_dim), dtype=np.float32)
    first = ctrl.act(obs)
    ctrl.reset()
    again = ctrl.act(obs)
    if first.tobytes() != again.tobytes():
        raise OutsidePolicyError(f"{policy.label} gives different actions for the same "
                                 f"observation and state; export the deterministic action "
                                 f"(the mean), not a sample")


def file_factory(ref: str, task: str | None = None
                 ) -> tuple[str, Callable[[Any, int], Controller], str]:
    """``(task, factory(nominal, num_envs), label)`` of a policy file."""
    policy = load_policy_file(ref, task)
    return policy.task, policy.factory(), policy.label


__all__ = ["CALLABLE_RE", "OUTPUTS", "POLICY_SUFFIXES", "CheckedController",
           "FilePolicyController", "ObsNorm", "OutsidePolicyError", "PolicyFile", "Sidecar",
           "callable_factory", "check_actions", "file_factory", "is_callable_ref", "is_file_ref",
           "load_policy_file", "pin_callable", "read_sidecar", "read_vecnormalize",
           "resolve_callable", "sidecar_path", "split_pin", "task_dims", "write_sidecar"]
