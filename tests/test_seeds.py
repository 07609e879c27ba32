"""Seeds disjoint by construction, held-out kept out of training: ``smc_gym.agents.core.seeds`` and
the
supports of ``smc_gym.scenarios`` (training support, ``covers``)."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
import yaml

from smc_gym.agents.core import seeds
from smc_gym.agents.core.seeds import (
    EVAL_SEEDS,
    TRAIN_ENV_SEEDS,
    TUNING_SEEDS,
    VALIDATION_SEEDS,
    Span,
    algorithm_seed,
    check_partition,
    check_training_seed,
    eval_seeds,
    seed_ranges,
    train_env_seed,
    train_env_seeds,
    tuning_seeds,
    validation_seeds,
)
from smc_gym.config import ConfigError
from smc_gym.scenarios import (
    HELDOUT,
    Support,
    check_training_env,
    covers,
    field_support,
    heldout_fields,
    selected_on_test,
    training_support,
)
from smc_gym.tasks import TASK_SPECS

ROOT = Path(__file__).resolve().parents[1]


def _schema_limits() -> dict[str, int]:
    """The limits the config schemas accept, read from the schemas themselves."""
    from smc_gym.agents.benchmark import config as benchmark
    from smc_gym.agents.learning import config as train_config

    train = train_config.SCHEMA["properties"]["train"]["properties"]
    ev = train_config.SCHEMA["properties"]["eval"]["properties"]
    bench_seeds = benchmark.SCHEMA["properties"]["entries"]["items"]["properties"]["seeds"]
    bench_suite = benchmark.SCHEMA["properties"]["suites"]["items"]["properties"]
    assert train["seed"]["minimum"] == 0 and train["num_envs"]["minimum"] == 1
    # a benchmark scores training seeds below the tuning trials' own
    assert bench_seeds["items"]["maximum"] == seeds.MAX_BENCHMARK_TRAIN_SEED
    assert seeds.MAX_BENCHMARK_TRAIN_SEED < seeds.TUNING_TRAIN_SEED <= train["seed"]["maximum"]
    assert bench_suite["episodes"]["maximum"] <= ev["final_episodes"]["maximum"]
    return {"max_train_seed": train["seed"]["maximum"],
            "max_num_envs": train["num_envs"]["maximum"],
            "max_validation": ev["validation_episodes"]["maximum"],
            "max_eval": ev["final_episodes"]["maximum"]}


# --- the partition ------------------------------------------------------------------------------

def test_the_schemas_accept_exactly_the_limits_the_partition_is_checked_for():
    limits = _schema_limits()
    assert limits == {"max_train_seed": seeds.MAX_TRAIN_SEED, "max_num_envs": seeds.MAX_NUM_ENVS,
                      "max_validation": seeds.MAX_VALIDATION_EPISODES,
                      "max_eval": seeds.MAX_EVAL_EPISODES}
    # and the partition holds for them, over the whole accepted space
    assert check_partition(**limits) == seeds.SEED_RANGES


def test_ranges_are_disjoint_and_in_the_documented_order():
    r = seeds.SEED_RANGES
    assert r == {"training env": range(2_000_000, 6_096_000), "tuning": range(980_000, 981_000),
                 "validation": range(990_000, 991_000),
                 "evaluation": range(1_000_000, 1_001_000)}
    for (a, ra), (b, rb) in itertools.combinations(r.items(), 2):
        assert not set(ra) & set(rb), (a, b)
    assert tuple(r["evaluation"]) == EVAL_SEEDS


def test_span_images_hold_every_value_and_are_tight_at_their_ends():
    # the interval image over a small box holds every value the derivation takes there (so a
    # disjointness check on images is safe) and both ends are values it takes (so it is tight)
    for (s0, s1), (i0, i1) in itertools.product([(0, 0), (0, 7), (3, 9)], [(0, 0), (0, 5)]):
        got = seeds._train_env(Span(s0, s1), Span(i0, i1)).as_range()
        want = {seeds._train_env(s, i) for s in range(s0, s1 + 1) for i in range(i0, i1 + 1)}
        assert want <= set(got) and {got.start, got.stop - 1} <= want
    full = seeds._train_env(Span(0, 2), Span(0, seeds.ENV_SEED_STRIDE - 1)).as_range()
    assert set(full) == {seeds._train_env(s, i) for s in range(3)
                         for i in range(seeds.ENV_SEED_STRIDE)}  # blocks abut: exact
    assert 3 * Span(-1, 2) == Span(-3, 6) and Span(1, 2) + 5 == Span(6, 7)
    with pytest.raises(ValueError):
        Span(2, 1)


def test_the_corners_of_the_accepted_space_land_inside_their_ranges():
    top = seeds.MAX_TRAIN_SEED
    assert train_env_seed(0, 0) == TRAIN_ENV_SEEDS.start
    assert train_env_seed(top, seeds.MAX_NUM_ENVS - 1) == TRAIN_ENV_SEEDS.stop - 1
    for n, fn, rng in ((seeds.MAX_TUNING_EPISODES, tuning_seeds, TUNING_SEEDS),
                       (seeds.MAX_VALIDATION_EPISODES, validation_seeds, VALIDATION_SEEDS),
                       (seeds.MAX_EVAL_EPISODES, eval_seeds, range(EVAL_SEEDS[0],
                                                                   EVAL_SEEDS[-1] + 1))):
        assert fn(1) == (rng.start,) and fn(n) == tuple(rng)
        for bad in (0, n + 1, True, 2.0):
            with pytest.raises(ConfigError, match=f"must be in 1..{n}"):
                fn(bad)


@pytest.mark.parametrize("limits,needle", [
    ({"max_num_envs": 4097}, "cross into the next training seed's block of 4096"),
    ({"max_eval": 1_000_001}, "evaluation seeds [1 000 000, 2 000 001) overlap training env"),
    ({"max_tuning": 10_001}, "tuning seeds [980 000, 990 001) overlap validation"),
    ({"max_validation": 10_001}, "validation seeds [990 000, 1 000 001) overlap evaluation"),
])
def test_raising_a_limit_past_the_next_range_fails_the_check(limits, needle):
    with pytest.raises(ValueError) as exc:
        check_partition(**limits)
    assert needle in str(exc.value)
    # the largest limits that still fit pass
    assert seed_ranges(max_eval=1_000_000)["evaluation"].stop == TRAIN_ENV_SEEDS.start


def test_training_seed_is_checked_against_the_accepted_range():
    assert check_training_seed(0) == 0 and check_training_seed(999) == 999
    for bad in (1000, -1, EVAL_SEEDS[0], VALIDATION_SEEDS[0], True, 1.0):
        with pytest.raises(ConfigError, match=r"training seed must be an integer in 0\.\.999"):
            check_training_seed(bad)
    with pytest.raises(ConfigError, match="index must be in 0..4095"):
        train_env_seed(1, 4096)
    with pytest.raises(ConfigError, match="num_envs must be in 1..4096"):
        train_env_seeds(1, 0)


def test_training_seeds_own_disjoint_blocks_of_env_seeds():
    # SB3 alone would seed env i with model.seed + i, so seeds 1, 2, 3 shared 30 of 32 streams
    blocks = [set(train_env_seeds(s, seeds.MAX_NUM_ENVS)) for s in (0, 1, 2, 998, 999)]
    for a, b in itertools.combinations(blocks, 2):
        assert not a & b
    assert algorithm_seed(1) == 1
    assert train_env_seeds(1, 3) == (2_004_096, 2_004_097, 2_004_098)


@pytest.mark.filterwarnings("ignore:You have specified a mini-batch size")
@pytest.mark.parametrize("name", ["contact_ppo", "contact_residual_ppo", "contact_sac",
                                  "bilateral_two_agent_shared_ppo",
                                  "bilateral_learned_master_smc_slave"])
def test_a_run_trains_on_exactly_its_training_env_seeds(name):
    pytest.importorskip("stable_baselines3")
    from smc_gym.agents.learning import config as train_config
    from smc_gym.agents.learning.train import make_model, make_train_env, seed_train_env

    cfg = train_config.load(ROOT / "configs" / "train" / f"{name}.yaml",
                            ["train.num_envs=3", "train.seed=7"])
    env, _ = make_train_env(cfg)
    model = make_model(cfg, env, None)
    seed_train_env(cfg, model)
    assert model.seed == algorithm_seed(7)
    env.reset()
    inner = env.venv.venv.venv  # VecNormalize -> VecMonitor -> SB3VecEnv -> vector env
    while not hasattr(inner, "np_random_seed") or hasattr(inner, "venv"):
        inner = inner.venv
    assert tuple(inner.np_random_seed) == train_env_seeds(7, 3)
    env.close()


def test_validation_uses_the_validation_seeds():
    pytest.importorskip("stable_baselines3")
    import smc_gym.agents.learning.train

    assert smc_gym.agents.learning.train.validation_seeds is validation_seeds


# --- supports and the held-out scenario ---------------------------------------------------------

def test_support_set_operations():
    s = Support.of(intervals=[(0.8, 1.2), (1.1, 1.5)], values=(1.0, 2.0))
    assert s.intervals == ((0.8, 1.5),) and s.values == (2.0,)
    assert s.contains(1.5) and s.contains(2) and not s.contains(1.6)
    assert s.includes(Support.of(intervals=[(0.9, 1.0)], values=(2.0,)))
    assert not s.includes(Support.of(intervals=[(1.4, 1.6)]))
    assert Support.of(values=("sine",)).contains("sine")
    assert not Support.of(values=("sine",)).contains("square")
    assert not Support.of(values=(1,)).contains(True)  # a bool is not a number here
    assert Support.of(intervals=[(3.0, 3.0)]) == Support.of(values=(3.0,))
    assert Support.of(values=(0, 0.0, False)).values == (0, False)
    assert s.describe() == "2 or [0.8, 1.5]"


def test_training_support_is_the_union_over_scenarios_except_heldout():
    contact = TASK_SPECS["contact"].scenarios
    assert training_support(contact, "ref_shape") == Support.of(values=("sine",))
    assert training_support(contact, "delay_steps") == Support.of(values=(0, 1, 2))
    assert training_support(contact, "force_limit") == Support.of(values=(0, 12, 20, 30, 40))
    assert training_support(contact, "mass_scale") == Support.of(intervals=[(0.8, 1.2)])
    assert training_support(contact, "control_dt") == Support.of(values=(1e-3, 1e-4))
    bilateral = TASK_SPECS["bilateral"].scenarios
    assert training_support(bilateral, "delay_steps") == Support.of(values=(0,))
    assert training_support(bilateral, "b_e") == Support.of(intervals=[(5.0, 30.0)],
                                                            values=(50.0,))
    assert "ref_shape" in heldout_fields(contact) and "wall" in heldout_fields(bilateral)


@pytest.mark.parametrize("task", list(TASK_SPECS))
def test_heldout_has_effects_outside_the_training_support(task):
    reg = TASK_SPECS[task].scenarios
    outside = [n for n in heldout_fields(reg)
               if not training_support(reg, n).includes(field_support(reg.get(HELDOUT), n))]
    assert len(outside) >= 5, outside


@pytest.mark.parametrize("task,scenario,env,needle", [
    ("contact", "heldout", {}, "scenario 'heldout' is evaluation only: contact training and "
                               "tuning accept paper, "),
    ("contact", "randomized", {"ref_shape": "square"},
     "env.ref_shape='square' is a held-out effect: only scenario 'heldout' samples it; training "
     "accepts 'sine'"),
    ("contact", "nominal", {"mass_scale": 1.3},
     "env.mass_scale=1.3 is a held-out effect: only scenario 'heldout' samples it; training "
     "accepts [0.8, 1.2]"),
    ("contact", "nominal", {"mass_scale": 3.0},
     "env.mass_scale=3.0 is outside the training support of a field that scenario 'heldout' "
     "varies; training accepts [0.8, 1.2]"),
    ("contact", "randomized", {"force_limit": 25}, "env.force_limit=25.0 is a held-out effect"),
    ("contact", "nominal", {"ref_freq": 7.0}, "training accepts 6.28319"),
    ("bilateral", "sponge", {"delay_steps": 5},
     "env.delay_steps=5 is a held-out effect: only scenario 'heldout' samples it; training "
     "accepts 0"),
    ("bilateral", "randomized", {"op_shape": "tap"}, "training accepts 'ramp_hold'"),
    ("bilateral", "heldout", {}, "bilateral training and tuning accept free, sponge, steel, "
                                 "randomized"),
    ("bilateral", "nope", {}, "unknown bilateral scenario 'nope'; training and tuning accept"),
])
def test_training_refuses_heldout_and_heldout_values(task, scenario, env, needle):
    with pytest.raises(ConfigError) as exc:
        check_training_env(TASK_SPECS[task].scenarios, scenario, env)
    msg = str(exc.value)
    assert "\n" not in msg and needle in msg, msg


@pytest.mark.parametrize("task,scenario,env", [
    ("contact", "nominal", {"mass_scale": 1.1, "time_limit": 0.2}),  # inside the interval
    ("contact", "randomized-delay", {"delay_steps": 2}),
    ("contact", "nominal", {"force_limit": 20.0, "w_track": 2.0, "m0": 0.2}),
    ("contact", "nominal", {"control_dt": 1e-4, "sim_dt": 1e-5}),
    ("bilateral", "sponge", {"k_e": 2e3, "alpha": 2.0, "time_limit": 0.2}),
    ("bilateral", "free", {}),
])
def test_training_accepts_values_inside_the_training_support(task, scenario, env):
    check_training_env(TASK_SPECS[task].scenarios, scenario, env)


# --- covers ------------------------------------------------------------------------------------

@pytest.mark.parametrize("task,train,train_env,suite,suite_env,want", [
    ("contact", "randomized", {}, "nominal", {}, True),
    ("contact", "randomized", {}, "randomized", {}, True),
    ("contact", "randomized", {}, "nominal-limit12", {}, True),
    ("contact", "randomized", {}, "heldout", {}, False),
    ("contact", "randomized", {}, "randomized-delay", {}, False),
    ("contact", "randomized-delay", {}, "randomized", {}, True),
    ("contact", "randomized", {}, "paper", {}, False),  # control_dt 1e-4
    ("contact", "nominal", {}, "randomized", {}, False),
    ("contact", "nominal", {}, "nominal", {}, True),
    ("contact", "randomized", {}, "nominal", {"mass_scale": 1.1}, True),  # pinned, inside
    ("contact", "randomized", {}, "nominal", {"mass_scale": 1.3}, False),
    ("contact", "randomized", {"mass_scale": 1.0}, "randomized", {}, False),  # pinned in training
    ("contact", "nominal", {"mass_scale": 1.1}, "nominal", {"mass_scale": 1.1}, True),
    ("contact", "randomized", {"time_limit": 0.2}, "randomized", {}, False),  # every field counts
    ("contact", "randomized", {"time_limit": 0.2}, "randomized", {"time_limit": 0.2}, True),
    ("bilateral", "randomized", {}, "sponge", {}, True),
    ("bilateral", "randomized", {}, "steel", {}, False),  # b_e = 50 outside U[5, 30]
    ("bilateral", "randomized", {}, "free", {}, False),  # no wall
    ("bilateral", "sponge", {}, "sponge", {}, True),
    ("bilateral", "sponge", {}, "steel", {}, False),
    ("bilateral", "randomized", {}, "heldout", {}, False),
])
def test_covers(task, train, train_env, suite, suite_env, want):
    assert covers(TASK_SPECS[task].scenarios, train, train_env, suite, suite_env) is want


@pytest.mark.parametrize("task,train,train_env,suite,suite_env,want", [
    ("bilateral", "sponge", {}, "sponge", {}, True),  # nothing sampled: the test episode
    ("bilateral", "sponge", None, "sponge", {}, True),  # no overrides either way
    ("contact", "nominal", {"time_limit": 0.2}, "nominal", {"time_limit": 0.2}, True),
    ("contact", "nominal", {"time_limit": 0.2}, "nominal", {}, False),  # other overrides
    ("bilateral", "sponge", {}, "steel", {}, False),  # another scenario
    ("contact", "randomized", {}, "randomized", {}, False),  # fresh parameters per seed
    ("piezo", "randomized", {}, "randomized", {}, False),
])
def test_selected_on_test(task, train, train_env, suite, suite_env, want):
    assert selected_on_test(TASK_SPECS[task].scenarios, train, train_env, suite,
                            suite_env) is want


def _run_folder(tmp_path, task, name, scenario, env):
    """A run folder with only its config: what the benchmark reads of a stratum's training."""
    d = tmp_path / name
    d.mkdir()
    (d / "config.yaml").write_text(yaml.safe_dump(
        {"name": name, "task": task, "scenario": scenario, "env": env,
         "algo": {"name": "ppo"}, "train": {"seed": 1}}))
    return {"ref": str(d), "seed": 1}


def test_benchmark_marks_learned_entries_in_distribution(tmp_path):
    from smc_gym.agents.benchmark.scoring import _in_distribution

    def run(name, scenario, env):
        return _run_folder(tmp_path, "contact", name, scenario, env)

    rnd, nom = run("rnd", "randomized", {}), run("nom", "nominal", {})
    suite = {"task": "contact", "scenario": "nominal", "env": {}}
    held = {**suite, "scenario": "heldout"}
    assert _in_distribution({"kind": "run", "strata": [rnd]}, suite) is True
    assert _in_distribution({"kind": "run", "strata": [rnd]}, held) is False
    assert _in_distribution({"kind": "run", "strata": [rnd, nom]}, suite) is True
    assert _in_distribution({"kind": "train", "strata": [rnd, nom]},
                            {**suite, "scenario": "randomized"}) is False
    assert _in_distribution({"kind": "baseline", "strata": [{"ref": "smc"}]}, suite) is None
    missing = {"ref": str(tmp_path / "not-trained"), "seed": 2}
    assert _in_distribution({"kind": "train", "strata": [missing]}, suite) is None


def test_benchmark_gives_no_verdict_where_every_stratum_chose_its_checkpoint(tmp_path):
    from smc_gym.agents.benchmark.scoring import _selected_on_test

    def run(name, scenario, env):
        return _run_folder(tmp_path, "bilateral", name, scenario, env)

    sponge, short = run("sponge", "sponge", {}), run("short", "sponge", {"time_limit": 0.2})
    rnd = run("rnd", "randomized", {})
    assert _selected_on_test({"kind": "train", "strata": [sponge]}, "bilateral", "sponge", {})
    # one stratum trained elsewhere, or other overrides: its score is a test
    assert not _selected_on_test({"kind": "train", "strata": [sponge, rnd]}, "bilateral",
                                 "sponge", {})
    assert not _selected_on_test({"kind": "train", "strata": [short]}, "bilateral", "sponge", {})
    assert _selected_on_test({"kind": "train", "strata": [short]}, "bilateral", "sponge",
                             {"time_limit": 0.2})
    assert not _selected_on_test({"kind": "train", "strata": [rnd]}, "bilateral", "randomized",
                                 {})
    assert not _selected_on_test({"kind": "baseline", "strata": [{"ref": "smc"}]}, "bilateral",
                                 "sponge", {})


def test_shipped_agents_are_marked_on_their_training_scenario():
    from smc_gym.agents.benchmark.config import shipped_agents, shipped_runs
    from smc_gym.agents.benchmark.scoring import _in_distribution

    for name in shipped_agents():
        runs = shipped_runs(name)
        cfg = yaml.safe_load((runs[0] / "config.yaml").read_text())
        entry = {"kind": "agent", "strata": [{"ref": str(r)} for r in runs]}
        own = {"task": cfg["task"], "scenario": cfg["scenario"], "env": {}}
        assert _in_distribution(entry, own) is True, name
        assert _in_distribution(entry, {**own, "scenario": HELDOUT}) is False, name
