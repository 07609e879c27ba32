"""Train configs and their defaults: every config resolves to its pinned resolution, defaults
live in one file (``configs/train_defaults.yaml``) and no config repeats one, and a bad
defaults file or run config is a one-line error (exit code 2 on the CLI)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from smc_gym.agents.benchmark.config import shipped_agents, shipped_runs
from smc_gym.agents.cli import main
from smc_gym.agents.learning import config as train_config
from smc_gym.agents.learning.policy import read_run_config
from smc_gym.config import ConfigError

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs" / "train").glob("*.yaml"))
#: the resolved configs of configs/train/*.yaml, as ``train`` writes them to a run folder, pinned
#: before the defaults moved into configs/train_defaults.yaml
PINNED = ROOT / "tests" / "golden" / "train_configs"
DEFAULTS_FILE = ROOT / "configs" / "train_defaults.yaml"
#: keys a run config always states: what it is, and the algorithm that picks its defaults block
STATED = {("name",), ("task",), ("algo", "name")}


def _as_written(cfg: dict[str, Any]) -> str:
    return yaml.safe_dump(cfg, sort_keys=False)  # as agents/learning/train.py writes config.yaml


def _leaves(d: dict[str, Any], prefix: tuple[str, ...] = ()):
    """``(path, value)`` of every leaf; ``env`` is one value (a run's env replaces the
    default's whole, it does not merge)."""
    for k, v in d.items():
        if isinstance(v, dict) and v and k != "env":
            yield from _leaves(v, (*prefix, k))
        else:
            yield (*prefix, k), v


def _get(d: dict[str, Any], path: tuple[str, ...]) -> Any:
    for k in path:
        if not isinstance(d, dict) or k not in d:
            return KeyError
        d = d[k]
    return d


def _raw(path: Path) -> dict[str, Any]:
    return yaml.safe_load(path.read_text())


# --- resolution ----------------------------------------------------------------------------------

def test_every_config_has_a_pinned_resolution():
    assert len(CONFIGS) >= 18
    assert sorted(p.name for p in PINNED.glob("*.yaml")) == [p.name for p in CONFIGS]


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_a_config_resolves_to_its_pinned_resolution(path):
    cfg = train_config.load(path)
    pinned = (PINNED / path.name).read_text()
    assert cfg == yaml.safe_load(pinned)
    assert _as_written(cfg) == pinned  # key order included: config.yaml reads the same


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_resolving_a_resolved_config_gives_it_back(path):
    # --resume and the benchmark's reuse of a run folder resolve the recorded config again
    cfg = train_config.load(path)
    assert _as_written(train_config.resolve(copy.deepcopy(cfg))) == _as_written(cfg)


#: defaults that changed after some shipped agents were trained, with the value they trained
#: with: a shipped agent is pinned by its own files (and held to its scores by
#: tests/test_shipped.py), so it keeps them until it is retrained
SHIPPED_BEFORE = {"eval.validation_episodes": 16}  # 32 since 16 over-select
#: the shipped agents not yet retrained under today's defaults, and whether each trained with
#: the reward floor (on by default since); every other one is its config as it resolves today
#: (all nine are retrained: none is left)
NOT_RETRAINED: dict[str, bool] = {}


def _shipped_before(name: str) -> list[str]:
    if name not in NOT_RETRAINED:
        return []
    floor = "true" if NOT_RETRAINED[name] else "false"
    return [*(f"{k}={v}" for k, v in SHIPPED_BEFORE.items()), f"normalize.reward_floor={floor}"]


def test_shipped_agents_record_what_their_config_resolves_to():
    # every shipped training seed is its config with only train.seed changed, in its seed's
    # folder, and the defaults it trained with where a default changed since
    runs = [run for name in shipped_agents() for run in shipped_runs(name)]
    assert len(shipped_agents()) >= 5
    for run in runs:
        written, name = run / "config.yaml", run.parent.name
        path = ROOT / "configs" / "train" / f"{name}.yaml"
        assert path.is_file(), name
        cfg = train_config.load(path, [f"train.seed={run.name}", *_shipped_before(name)])
        assert read_run_config(run) == cfg, (name, run.name)
        assert written.read_text() == _as_written(cfg), (name, run.name)


def test_layers_later_wins_and_the_algorithm_picks_its_block():
    layers = train_config.read_defaults()
    common, sac = layers["common"], layers["sac"]
    path = ROOT / "configs" / "train" / "contact_ppo.yaml"
    raw = _raw(path)
    ppo = train_config.load(path)
    assert ppo["train"]["total_timesteps"] == raw["train"]["total_timesteps"]  # the run config
    assert ppo["train"]["seed"] == common["train"]["seed"]  # common
    assert ppo["algo"]["n_steps"] == layers["ppo"]["algo"]["n_steps"]  # the ppo block
    # --set is the last layer, and a --set algo.name takes that algorithm's block
    cfg = train_config.load(path, ["algo.name=sac", "train.seed=3"])
    assert cfg["algo"] == {**common["algo"], **sac["algo"], "name": "sac"}
    assert cfg["train"]["num_envs"] == sac["train"]["num_envs"] != common["train"]["num_envs"]
    assert cfg["train"]["seed"] == 3
    assert cfg["train"]["total_timesteps"] == raw["train"]["total_timesteps"]
    # a mapping merges key by key, a list replaces
    cfg = train_config.load(path, ["algo.policy_kwargs.log_std_init=-2.0",
                                   "eval.final_scenarios=[randomized]"])
    assert cfg["algo"]["policy_kwargs"] == {**layers["ppo"]["algo"]["policy_kwargs"],
                                            "log_std_init": -2.0}
    assert cfg["eval"]["final_scenarios"] == ["randomized"]


def test_the_resolved_config_is_complete():
    # every key of every section but algo (whose unset keywords take SB3's defaults) and env
    cfg = train_config.resolve({"name": "x", "task": "contact"})
    for section in ("train", "normalize", "residual", "team", "eval"):
        schema = train_config.SCHEMA["properties"][section]["properties"]
        assert set(cfg[section]) == set(schema), section
    assert cfg["scenario"] and cfg["algo"]["name"] == "ppo"


# --- defaults in one place -----------------------------------------------------------------------

def test_the_defaults_are_one_file_linked_into_the_package():
    assert train_config.DEFAULTS_PATH == DEFAULTS_FILE.resolve()
    link = ROOT / "agents" / "learning" / "train_defaults.yaml"
    assert link.is_symlink() and link.resolve() == DEFAULTS_FILE.resolve()
    pyproject = (ROOT / "pyproject.toml").read_text()
    # package data of smc_gym.agents.learning (the wheel holds a copy)
    assert '"smc_gym.agents.learning" = ["train_defaults.yaml"]' in pyproject
    assert not hasattr(train_config, "DEFAULTS")  # no second copy in code


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_a_config_repeats_no_default(path):
    raw = _raw(path)
    defaults = train_config.defaults_for(raw.get("algo", {}).get("name", "ppo"),
                                         train_config.read_defaults())
    repeated = [".".join(k) for k, v in _leaves(raw)
                if k not in STATED and _get(defaults, k) == v]
    assert not repeated, f"{path.name} repeats the defaults of {repeated}"


def test_a_hyperparameter_every_run_of_an_algorithm_sets_alike_is_a_default():
    by_algo: dict[str, list[dict[str, Any]]] = {}
    for path in CONFIGS:
        raw = _raw(path)
        by_algo.setdefault(raw["algo"]["name"], []).append(raw)
    for algo, raws in by_algo.items():
        if len(raws) < 2:
            continue
        first = {k: v for k, v in _leaves(raws[0]["algo"]) if k != ("name",)}
        shared = [".".join(k) for k, v in first.items()
                  if all(_get(r["algo"], k) == v for r in raws[1:])]
        assert not shared, f"every {algo} config sets {shared} alike: move it to its block"


# --- bad input -----------------------------------------------------------------------------------

def _defaults() -> dict[str, Any]:
    return yaml.safe_load(DEFAULTS_FILE.read_text())


def _with(change) -> dict[str, Any]:
    d = _defaults()
    change(d)
    return d


BAD_DEFAULTS = [
    (lambda d: d.update(dqn={"algo": {}}),
     "unknown key 'dqn'; accepted: common, ppo, recurrent_ppo, sac, td3"),
    (lambda d: d["ppo"]["algo"].update(n_stepz=256),
     "unknown key 'ppo.algo.n_stepz'; accepted: batch_size, clip_range, ent_coef"),
    (lambda d: d["ppo"]["algo"].update(buffer_size=10), "unknown key 'ppo.algo.buffer_size'"),
    (lambda d: d["sac"]["algo"].update(name="sac"), "unknown key 'sac.algo.name'"),
    (lambda d: d["ppo"].update(residual={"enabled": True}),
     "unknown key 'ppo.residual'; accepted: algo, eval, normalize, train"),
    (lambda d: d["common"]["algo"].update(n_steps=256),
     "unknown key 'common.algo.n_steps'; accepted: batch_size, gamma, learning_rate, name, "
     "policy_kwargs"),
    (lambda d: d["common"]["train"].update(sed=1), "unknown key 'common.train.sed'"),
    (lambda d: d["ppo"]["algo"].update(n_steps="many"),
     "ppo.algo.n_steps: 'many' is not of type 'integer'"),
    (lambda d: d["td3"]["train"].update(num_envs=16.5),
     "td3.train.num_envs: 16.5 is not of type 'integer'"),
    (lambda d: d["common"]["normalize"].update(obs="yes"),
     "common.normalize.obs: 'yes' is not of type 'boolean'"),
    (lambda d: d["common"]["algo"].update(name="dqn"),
     "common.algo.name: 'dqn' is not accepted; accepted: ppo, sac, td3, recurrent_ppo"),
    (lambda d: d["common"]["train"].pop("seed"), "common.train: 'seed' is a required property"),
    (lambda d: d.pop("common"), "defaults: 'common' is a required property"),
    (lambda d: d["ppo"]["algo"]["policy_kwargs"].update(activation_fn="Tanh"),
     "ppo.algo.policy_kwargs.activation_fn: 'Tanh' is not accepted; accepted: tanh, relu"),
]


@pytest.mark.parametrize("change,needle", BAD_DEFAULTS, ids=[n[:40] for _, n in BAD_DEFAULTS])
def test_a_bad_defaults_file_is_a_one_line_error_naming_the_key(tmp_path, change, needle):
    bad = tmp_path / "defaults.yaml"
    bad.write_text(yaml.safe_dump(_with(change), sort_keys=False))
    for call in (lambda: train_config.read_defaults(bad),
                 lambda: train_config.resolve({"name": "x", "task": "contact"}, bad),
                 lambda: train_config.load(CONFIGS[0], (), bad)):
        with pytest.raises(ConfigError) as err:
            call()
        msg = str(err.value)
        assert needle in msg and str(bad) in msg and "\n" not in msg, msg


@pytest.mark.parametrize("text,needle", [
    (None, "train defaults file '{}' does not exist"),
    ("", "train defaults file '{}' is empty"),
    ("common: [unclosed", "not valid YAML"),
    ("[1, 2]", "defaults: [1, 2] is not of type 'object'"),
], ids=["missing", "empty", "invalid YAML", "not a mapping"])
def test_a_missing_or_unreadable_defaults_file_is_a_one_line_error(tmp_path, text, needle):
    path = tmp_path / "defaults.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(ConfigError) as err:
        train_config.load(CONFIGS[0], (), path)
    msg = str(err.value)
    assert needle.format(path) in msg and str(path) in msg and "\n" not in msg, msg


@pytest.mark.parametrize("raw,needle", [
    ({"algo": {"name": "ppo", "n_stepz": 3}}, "unknown key 'algo.n_stepz'; accepted: "),
    ({"algo": {"name": "sac", "n_steps": 256}}, "unknown key 'algo.n_steps'"),
    ({"algo": {"name": "ppo", "n_steps": "many"}}, "algo.n_steps: 'many' is not of type"),
    ({"algo": {"name": "ppo", "policy_kwargs": {"log_std_init": "low"}}},
     "algo.policy_kwargs.log_std_init: 'low' is not of type 'number'"),
    ({"algo": {"name": "dqn"}},
     "algo.name: 'dqn' is not accepted; accepted: ppo, sac, td3, recurrent_ppo"),
    ({"train": {"num_envs": "32"}}, "train.num_envs: '32' is not of type 'integer'"),
    ({"defaults": "mine.yaml"}, "unknown key 'defaults'; accepted: algo, env, eval, memory, "
                                "name"),
])
def test_a_bad_run_config_is_a_one_line_error_naming_the_key(raw, needle):
    with pytest.raises(ConfigError) as err:
        train_config.resolve({"name": "x", "task": "contact", **raw})
    assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


def _cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_cli_exits_2_on_a_bad_defaults_file(tmp_path, capsys, monkeypatch):
    bad = tmp_path / "defaults.yaml"
    bad.write_text(yaml.safe_dump(_with(lambda d: d["sac"]["algo"].update(bufer_size=9))))
    monkeypatch.setattr(train_config, "DEFAULTS_PATH", bad)
    code, out, err = _cli(capsys, "train", str(ROOT / "configs/train/contact_sac.yaml"),
                          "--runs-dir", str(tmp_path / "runs"))
    assert code == 2 and out == ""
    assert err.startswith("smc-gym: error: ") and err.count("\n") == 1, err
    assert "unknown key 'sac.algo.bufer_size'; accepted: " in err and str(bad) in err
    monkeypatch.setattr(train_config, "DEFAULTS_PATH", tmp_path / "gone.yaml")
    code, out, err = _cli(capsys, "train", str(ROOT / "configs/train/contact_ppo.yaml"),
                          "--runs-dir", str(tmp_path / "runs"))
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "train defaults file" in err and "gone.yaml' does not exist" in err
    assert not (tmp_path / "runs").exists()


def test_cli_exits_2_on_a_bad_run_config_or_override(tmp_path, capsys):
    path = tmp_path / "run.yaml"
    path.write_text("name: x\ntask: contact\nalgo: {name: td3, policy_delay: two}\n")
    code, out, err = _cli(capsys, "train", str(path), "--runs-dir", str(tmp_path / "runs"))
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "algo.policy_delay: 'two' is not of type 'integer'" in err
    code, out, err = _cli(capsys, "train", str(ROOT / "configs/train/contact_td3.yaml"),
                          "--set", "algo.n_epochs=3", "--runs-dir", str(tmp_path / "runs"))
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "unknown key 'algo.n_epochs'; accepted: action_noise_std, batch_size" in err


# --- docs/training.md ----------------------------------------------------------------------------

TRAINING_MD = ROOT / "docs" / "training.md"


def test_the_resolution_example_in_the_docs_is_the_config_and_its_resolution():
    text = TRAINING_MD.read_text()
    marker = "<!-- resolved: configs/train/contact_residual_ppo.yaml -->\n```yaml\n"
    assert text.count(marker) == 1
    block = text.split(marker, 1)[1].split("```", 1)[0]
    path = ROOT / "configs" / "train" / "contact_residual_ppo.yaml"
    assert block == _as_written(train_config.load(path))
    marker = "<!-- run config: configs/train/contact_residual_ppo.yaml -->\n```yaml\n"
    assert text.count(marker) == 1
    assert yaml.safe_load(text.split(marker, 1)[1].split("```", 1)[0]) == _raw(path)


def test_the_key_table_in_the_docs_states_the_defaults_file():
    import re

    layers = train_config.read_defaults()
    row = re.compile(r"^\| `(\w+)\.(\w+)` \| ([^|(]+?)(?: \(([^)]*)\))? \|", re.M)
    stated: dict[tuple[str, str], dict[str, Any]] = {}
    table = TRAINING_MD.read_text().split("| key | default | meaning |\n", 1)[1].split("\n\n")[0]
    for section, key, value, per_algo in row.findall(table):
        if key not in layers["common"].get(section, {}):
            continue  # "the algorithm's block": the file itself is the reference
        assert yaml.safe_load(value.strip("` ")) == layers["common"][section][key], (section, key)
        for part in filter(None, per_algo.split(";")):
            names, _, v = part.partition(":")
            for algo in names.split(","):
                stated.setdefault((section, key), {})[algo.strip().lower()] = yaml.safe_load(v)
    for algo in train_config.ALGOS:
        for section in ("train", "normalize", "eval"):
            for key, v in layers.get(algo, {}).get(section, {}).items():
                assert stated.get((section, key), {}).get(algo) == v, (algo, section, key)
    assert {a for per in stated.values() for a in per} <= set(train_config.ALGOS)
