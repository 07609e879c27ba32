"""The one YAML schema of a training run, validated on load, and its defaults.

A run config has eight sections, ``scenario``, ``env``, ``algo``, ``train``, ``normalize``,
``residual``, ``team`` and ``eval``, besides ``name`` and ``task``, the only required keys. It
says only what differs from the defaults (``configs/train/contact_residual_ppo.yaml``)::

    name: contact_residual_ppo   # run folder runs/<name>/<seed>/
    task: contact                # contact | bilateral
    scenario: randomized         # training scenario, never heldout (default: the task's)
    algo:                        # stable-baselines3 algorithm and its keyword arguments
      name: ppo                  # ppo | sac | td3
      learning_rate: 1.0e-4
      policy_kwargs: {log_std_init: -2.0}
    train: {total_timesteps: 2000000}
    residual: {enabled: true}    # a residual on the SMC (smc_gym.agents.learning.residual)

Every other value comes from the defaults file, ``configs/train_defaults.yaml``
(:data:`DEFAULTS_PATH`): its ``common`` block, then the block of the run's algorithm, then the
run config, then ``--set section.key=value`` overrides, later layers winning
(:func:`resolve`). The resolved config, which a run writes to its folder, holds every value of
those layers, so a run folder does not depend on the defaults file. ``docs/training.md``
documents every key. An unknown key, a wrong type or an unknown algorithm, in a run config or
in the defaults file, is a :class:`~smc_gym.config.ConfigError` whose one-line message names
the key and what is accepted. ``policy_kwargs`` is real YAML, never a string to evaluate.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import jsonschema

from smc_gym.agents.core.seeds import (
    MAX_EVAL_EPISODES,
    MAX_NUM_ENVS,
    MAX_TRAIN_SEED,
    MAX_VALIDATION_EPISODES,
)
from smc_gym.agents.learning.lr_schedule import LR_SCHEDULES, check_lr_keys
from smc_gym.config import ConfigError, parse_assignments, read_yaml
from smc_gym.scenarios import check_training_env
from smc_gym.tasks import TASK_SPECS

ALGOS = ("ppo", "sac", "td3", "recurrent_ppo")
#: the on-policy algorithms (rollouts of n_steps, no replay buffer)
ON_POLICY = ("ppo", "recurrent_ppo")
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")
# MAX_TRAIN_SEED, MAX_NUM_ENVS and the episode counts come from smc_gym.agents.core.seeds, whose
# ranges are
# disjoint for every value the schema accepts (tests/test_seeds.py checks they are the same)

_num = {"type": "number"}
_int = {"type": "integer"}
_pos_int = {"type": "integer", "minimum": 1}
_nonneg_int = {"type": "integer", "minimum": 0}
_unit = {"type": "number", "exclusiveMinimum": 0, "maximum": 1}

_NET_ARCH = {"oneOf": [
    {"type": "array", "items": _pos_int, "maxItems": 8},
    {"type": "object", "additionalProperties": False,
     "properties": {k: {"type": "array", "items": _pos_int, "maxItems": 8}
                    for k in ("pi", "vf", "qf")}},
]}
_POLICY_KWARGS = {"type": "object", "additionalProperties": False, "properties": {
    "net_arch": _NET_ARCH,
    "activation_fn": {"enum": list(ACTIVATIONS)},
    "log_std_init": _num,
    "ortho_init": {"type": "boolean"},
    "n_critics": _pos_int,
    "share_features_extractor": {"type": "boolean"},
}}
#: sb3-contrib's RecurrentPPO takes the LSTM's settings besides the MLP's
_RECURRENT_POLICY_KWARGS = {**_POLICY_KWARGS, "properties": {
    **_POLICY_KWARGS["properties"], "lstm_hidden_size": _pos_int, "n_lstm_layers": _pos_int,
    "shared_lstm": {"type": "boolean"}, "enable_critic_lstm": {"type": "boolean"}}}
_lr = {"type": "number", "exclusiveMinimum": 0, "maximum": 1}
#: a learning rate over the run (smc_gym.agents.learning.lr_schedule), for every algorithm
_LR_SHAPE = {"lr_schedule": {"enum": list(LR_SCHEDULES)},
             "lr_final_fraction": {"type": "number", "minimum": 0, "maximum": 1}}
_action_noise = {"type": "number", "minimum": 0}
_COMMON_ALGO = {
    "name": {"enum": list(ALGOS)},
    "learning_rate": _lr,
    "gamma": _unit,
    "batch_size": _pos_int,
    "policy_kwargs": _POLICY_KWARGS,
}
#: keyword arguments accepted per algorithm (a subset of the SB3 constructors that makes
#: sense from a config file: no env, device, logging or seed, which the runner owns). A resolved
#: algo block lists its keys in this order, so a run's config.yaml reads the same whichever
#: layer (defaults, run config, --set) set a key.
ALGO_KEYS: dict[str, dict[str, Any]] = {
    "ppo": {"name": _COMMON_ALGO["name"], "learning_rate": _lr, **_LR_SHAPE,
            "n_steps": _pos_int, "batch_size": _pos_int, "n_epochs": _pos_int,
            "gamma": _unit, "gae_lambda": _unit,
            "clip_range": {"type": "number", "exclusiveMinimum": 0},
            "ent_coef": {"type": "number", "minimum": 0},
            "vf_coef": {"type": "number", "minimum": 0},
            "max_grad_norm": {"type": "number", "exclusiveMinimum": 0},
            "target_kl": {"type": ["number", "null"]}, "use_sde": {"type": "boolean"},
            "sde_sample_freq": _int, "normalize_advantage": {"type": "boolean"},
            "policy_kwargs": _POLICY_KWARGS},
    "sac": {"name": _COMMON_ALGO["name"], "learning_rate": _lr, **_LR_SHAPE,
            "buffer_size": _pos_int, "learning_starts": _nonneg_int, "batch_size": _pos_int,
            "tau": _unit, "train_freq": _pos_int, "gradient_steps": _int,
            "action_noise_std": _action_noise,
            "gamma": _unit,
            "ent_coef": {"oneOf": [{"type": "number", "exclusiveMinimum": 0},
                                   {"type": "string", "pattern": r"^auto(_[0-9.eE+-]+)?$"}]},
            "target_update_interval": _pos_int, "use_sde": {"type": "boolean"},
            "policy_kwargs": _POLICY_KWARGS},
    "recurrent_ppo": {"name": _COMMON_ALGO["name"], "learning_rate": _lr, **_LR_SHAPE,
                      "n_steps": _pos_int, "batch_size": _pos_int, "n_epochs": _pos_int,
                      "gamma": _unit, "gae_lambda": _unit,
                      "clip_range": {"type": "number", "exclusiveMinimum": 0},
                      "ent_coef": {"type": "number", "minimum": 0},
                      "vf_coef": {"type": "number", "minimum": 0},
                      "max_grad_norm": {"type": "number", "exclusiveMinimum": 0},
                      "target_kl": {"type": ["number", "null"]},
                      "normalize_advantage": {"type": "boolean"},
                      "policy_kwargs": _RECURRENT_POLICY_KWARGS},
    "td3": {"name": _COMMON_ALGO["name"], "learning_rate": _lr, **_LR_SHAPE,
            "buffer_size": _pos_int, "learning_starts": _nonneg_int, "batch_size": _pos_int,
            "tau": _unit, "train_freq": _pos_int, "gradient_steps": _int,
            "action_noise_std": _action_noise,
            "gamma": _unit, "policy_delay": _pos_int,
            "target_policy_noise": {"type": "number", "minimum": 0},
            "target_noise_clip": {"type": "number", "minimum": 0},
            "policy_kwargs": _POLICY_KWARGS},
}

SCHEMA: dict[str, Any] = {
    "type": "object", "additionalProperties": False, "required": ["name", "task"],
    "properties": {
        "name": {"type": "string", "pattern": r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"},
        "task": {"enum": list(TASK_SPECS)},
        "scenario": {"type": "string", "minLength": 1},
        "env": {"type": "object"},
        "algo": {"type": "object"},  # checked against ALGO_KEYS[algo.name]
        "train": {"type": "object", "additionalProperties": False, "properties": {
            "total_timesteps": {"type": "integer", "minimum": 1, "maximum": 10**9},
            "num_envs": {"type": "integer", "minimum": 1, "maximum": MAX_NUM_ENVS},
            "seed": {"type": "integer", "minimum": 0, "maximum": MAX_TRAIN_SEED},
            "torch_threads": {"type": "integer", "minimum": 1, "maximum": 64},
            "checkpoint_freq": _nonneg_int,
        }},
        "normalize": {"type": "object", "additionalProperties": False, "properties": {
            "obs": {"type": "boolean"}, "reward": {"type": "boolean"},
            "clip_obs": {"type": "number", "exclusiveMinimum": 0},
            "clip_reward": {"type": "number", "exclusiveMinimum": 0},
            "reward_floor": {"type": "boolean"},
        }},
        "residual": {"type": "object", "additionalProperties": False, "properties": {
            "enabled": {"type": "boolean"}, "base": {"type": "string"},
            "authority": {"type": "number", "minimum": 0, "maximum": 2},
            "integrate": {"enum": ["own", "applied"]},
            "side": {"enum": ["both", "master", "slave"]},
        }},
        "memory": {"type": "object", "additionalProperties": False, "properties": {
            "history": {"type": "integer", "minimum": 0, "maximum": 32},
        }},
        "schedule": {"type": "object", "additionalProperties": False, "properties": {
            "enabled": {"type": "boolean"}, "base": {"type": "string"},
            "bound": {"type": "number", "exclusiveMinimum": 1, "maximum": 100},
            "hold": {"enum": ["step", "episode"]},
            "delay_estimate": {"type": "boolean"},
        }},
        "team": {"type": "object", "additionalProperties": False, "properties": {
            "mode": {"enum": ["none", "shared", "independent", "master", "slave"]},
            "fixed": {"type": "string", "minLength": 1},
        }},
        "eval": {"type": "object", "additionalProperties": False, "properties": {
            "validation_episodes": {"type": "integer", "minimum": 1,
                                    "maximum": MAX_VALIDATION_EPISODES},
            "validation_freq": _pos_int,
            "final_episodes": {"type": "integer", "minimum": 1, "maximum": MAX_EVAL_EPISODES},
            "final_scenarios": {"type": "array", "items": {"type": "string", "minLength": 1}},
        }},
    },
}

SECTIONS = tuple(SCHEMA["properties"])
#: sections a resolved config holds only if its run config names them
OPTIONAL = ("memory", "schedule")

#: the defaults under every run config: ``configs/train_defaults.yaml`` in a clone (the package
#: links to it), a copy of it inside an installed package
DEFAULTS_PATH = (Path(__file__).parent / "train_defaults.yaml").resolve()
#: sections an algorithm's block of the defaults may set (scenario, env, residual and team
#: belong to a run, not to its algorithm)
ALGO_BLOCK_SECTIONS = ("algo", "train", "normalize", "eval")


def _complete(section: Mapping[str, Any]) -> dict[str, Any]:
    """``section``'s schema with every key required: ``common`` leaves no key of it unset."""
    return {**section, "required": list(section["properties"])}


_props = SCHEMA["properties"]
DEFAULTS_SCHEMA: dict[str, Any] = {
    "type": "object", "additionalProperties": False, "required": ["common"],
    "properties": {
        "common": {
            "type": "object", "additionalProperties": False,
            # schedule and memory are optional: a run config without them resolves without
            # them (the configs and run folders written before they existed stay as they were)
            "required": [s for s in SECTIONS if s not in ("name", "task", *OPTIONAL)],
            "properties": {
                "scenario": {"type": ["string", "null"], "minLength": 1},
                "env": _props["env"],
                "algo": {"type": "object", "additionalProperties": False, "required": ["name"],
                         "properties": _COMMON_ALGO},
                **{s: _complete(_props[s]) for s in ("train", "normalize", "residual",
                                                      "memory", "schedule", "team", "eval")},
            }},
        **{a: {"type": "object", "additionalProperties": False, "properties": {
            "algo": {"type": "object", "additionalProperties": False,
                     "properties": {k: v for k, v in ALGO_KEYS[a].items() if k != "name"}},
            **{s: _props[s] for s in ALGO_BLOCK_SECTIONS if s != "algo"},
        }} for a in ALGOS},
    },
}


def _path(error: jsonschema.ValidationError, root: str = "config") -> str:
    return ".".join(str(p) for p in error.absolute_path) or root


def _one_line(error: jsonschema.ValidationError, schema: Mapping[str, Any],
              root: str = "config") -> str:
    where = _path(error, root)
    if error.validator == "additionalProperties":
        accepted = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(accepted))
        key = f"{where}.{extra[0]}" if where != root else extra[0]
        return f"unknown key {key!r}; accepted: {', '.join(accepted)}"
    if error.validator == "enum":
        return (f"{where}: {error.instance!r} is not accepted; accepted: "
                f"{', '.join(map(str, error.validator_value))}")
    if error.validator == "required":
        return f"{where}: {error.message}"
    if error.validator in ("oneOf", "anyOf"):
        return f"{where}: {error.instance!r} does not match the accepted forms"
    return f"{where}: {error.message}"


def _validate(instance: Any, schema: Mapping[str, Any], root: str = "config",
              prefix: str = "") -> None:
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(instance), key=lambda e: (len(e.absolute_path),
                                                                     e.path))
    if errors:
        raise ConfigError(prefix + _one_line(errors[0], schema, root))


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict) and key != "env":
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def apply_overrides(raw: Mapping[str, Any], assignments: Mapping[str, Any]) -> dict[str, Any]:
    """``{"algo.learning_rate": 3e-4}`` applied to a raw config mapping (before validation)."""
    out = copy.deepcopy(dict(raw))
    for key, value in assignments.items():
        parts = key.split(".")
        if parts[0] not in SECTIONS or any(not p for p in parts):
            raise ConfigError(f"unknown key {key!r}: expected <section>.<key> with section one "
                              f"of {', '.join(SECTIONS)}")
        node = out
        for p in parts[:-1]:
            child = node.get(p)
            if child is None:
                child = node[p] = {}
            if not isinstance(child, dict):
                raise ConfigError(f"--set {key}: {p!r} is not a section")
            node = child
        node[parts[-1]] = value
    return out


def read_defaults(path: str | Path | None = None) -> dict[str, Any]:
    """The validated defaults file (``DEFAULTS_PATH`` unless ``path`` is given): ``common``,
    the defaults of every run, and one block per algorithm merged over it."""
    p = Path(DEFAULTS_PATH if path is None else path)
    raw = read_yaml(p, "train defaults file")
    _validate(raw, DEFAULTS_SCHEMA, root="defaults", prefix=f"train defaults file {str(p)!r}: ")
    return raw


def defaults_for(algo: str, defaults: Mapping[str, Any]) -> dict[str, Any]:
    """What a run of algorithm ``algo`` gets for every key it does not set: ``common`` with
    the algorithm's block merged over it."""
    out = _merge(defaults["common"], defaults.get(algo, {}))
    out["algo"]["name"] = algo
    return out


def _ordered(mapping: Mapping[str, Any], keys: Iterable[str]) -> dict[str, Any]:
    """``mapping`` with its keys in the order of ``keys`` (others last, as they came)."""
    rank = {k: i for i, k in enumerate(keys)}
    return dict(sorted(mapping.items(), key=lambda kv: rank.get(kv[0], len(rank))))


def resolve(raw: Mapping[str, Any], defaults: str | Path | None = None) -> dict[str, Any]:
    """Validate a raw config and fill in every default: the resolved config a run records.

    Later layers win: ``common`` of the defaults file (``defaults``, by default
    ``DEFAULTS_PATH``), its block for ``algo.name``, then ``raw``. A mapping merges key by key
    (``env`` excepted: it replaces), a value or a list replaces. Resolving a resolved config
    gives it back unchanged.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError(f"a run config must be a YAML mapping, got {type(raw).__name__}")
    _validate(dict(raw), SCHEMA)
    layers = read_defaults(defaults)
    name = dict(raw.get("algo", {})).get("name", layers["common"]["algo"]["name"])
    if name not in ALGOS:
        raise ConfigError(f"algo.name: {name!r} is not accepted; accepted: {', '.join(ALGOS)}")
    cfg = _merge(defaults_for(name, layers), raw)
    for section in OPTIONAL:
        if section not in raw:
            cfg.pop(section, None)
    algo = cfg["algo"] = _ordered(cfg["algo"], ALGO_KEYS[name])
    if isinstance(algo.get("policy_kwargs"), dict):
        algo["policy_kwargs"] = _ordered(algo["policy_kwargs"], _POLICY_KWARGS["properties"])
    _validate({"algo": algo}, {"properties": {"algo": {
        "type": "object", "additionalProperties": False, "properties": ALGO_KEYS[name]}}})
    check_lr_keys(algo)
    spec = TASK_SPECS[cfg["task"]]
    cfg["scenario"] = cfg["scenario"] or spec.default_scenario
    for sc in [cfg["scenario"], *cfg["eval"]["final_scenarios"]]:
        if sc not in spec.scenarios.names():
            raise ConfigError(f"unknown {spec.name} scenario {sc!r}; accepted: "
                              f"{', '.join(spec.scenarios.names())}")
    # env overrides: names and values; never heldout or a value only heldout samples
    check_training_env(spec.scenarios, cfg["scenario"], cfg["env"])
    res = cfg["residual"]
    if res["enabled"]:
        from smc_gym.agents.learning.residual import check_residual
        from smc_gym.baselines import CONTROLLERS

        check_residual(cfg["task"], res["authority"], res["integrate"], res["side"])
        if res["base"] not in CONTROLLERS[cfg["task"]]:
            raise ConfigError(f"residual.base: unknown {cfg['task']} controller "
                              f"{res['base']!r}; accepted: {', '.join(CONTROLLERS[cfg['task']])}")
    sched = cfg.get("schedule", {"enabled": False})
    if sched["enabled"]:
        from smc_gym.agents.learning.scheduled import check_schedule

        if res["enabled"]:
            raise ConfigError("schedule.enabled and residual.enabled cannot be combined: the "
                              "learned part either corrects the SMC's action or sets its gains")
        check_schedule(cfg["task"], sched["base"], sched["bound"], sched["hold"],
                       sched["delay_estimate"])
    team = cfg["team"]
    if team["mode"] != "none":
        if sched["enabled"]:
            raise ConfigError("schedule.enabled and team.mode cannot be combined")
        if cfg.get("memory", {}).get("history", 0):
            raise ConfigError("memory.history and team.mode cannot be combined: each agent's "
                              "row would need its own history; use team.mode none")
        from smc_gym.agents.learning.refs import fixed_factory
        from smc_gym.agents.learning.team import check_team, fixed_side

        check_team(team["mode"], cfg["task"], name, res["enabled"], bool(algo.get("use_sde")))
        if fixed_side(team["mode"]):
            fixed_factory(team["fixed"])  # a known controller or a run folder
    return cfg


def load(path: str | Path, overrides: Iterable[str] = (),
         defaults: str | Path | None = None) -> dict[str, Any]:
    """Read, override (``["algo.learning_rate=3e-4", ...]``), validate and resolve a config
    (:func:`resolve`; ``--set`` is the last layer)."""
    raw = read_yaml(path, "config file")
    return resolve(apply_overrides(raw, parse_assignments(overrides)), defaults)
