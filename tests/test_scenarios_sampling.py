"""Scenario.sample's precomputed plan against the general (checked) path, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from smc_gym.bilateral.scenarios import SCENARIOS as BILATERAL
from smc_gym.config import ConfigError
from smc_gym.contact.scenarios import SCENARIOS as CONTACT
from smc_gym.piezo.scenarios import SCENARIOS as PIEZO
from smc_gym.piezo.scenarios import has_work
from smc_gym.scenarios import Choice, LogUniform, Scenario, Uniform, _SamplePlan

ALL = [sc for reg in (CONTACT, BILATERAL, PIEZO) for sc in reg]


@pytest.mark.parametrize("scenario", ALL, ids=lambda sc: f"{sc.task}-{sc.name}")
def test_plan_draws_the_same_parameters_and_numbers_as_the_checked_path(scenario):
    sampled = sorted(scenario.ranges)
    override_sets = [{}, {"time_limit": 0.5}]
    if sampled:  # pinning a sampled field must not shift the other fields' draws
        override_sets.append({sampled[0]: getattr(scenario.base(), sampled[0])})
    for overrides in override_sets:
        for seed in range(40):
            fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
            for _ in range(3):
                a = scenario.sample(fast, overrides)
                b = scenario._sample_checked(slow, overrides)
                while scenario.has_work is not None and not scenario.has_work(b):
                    b = scenario._sample_checked(slow, overrides)  # the redraw, by hand
                assert a == b
                assert [type(v) for v in vars(a).values()] == [type(v) for v in vars(b).values()]
            assert fast.random() == slow.random()  # the generators are in the same state
        key = tuple(sorted(overrides.items()))
        assert isinstance(scenario._plans[key], _SamplePlan)  # the fast path was taken


def test_sampled_values_vary_and_stay_in_range():
    sc = BILATERAL.get("heldout")
    rng = np.random.default_rng(0)
    draws = [sc.sample(rng) for _ in range(200)]
    k_e = np.array([p.k_e for p in draws])
    assert k_e.min() >= 2e2 and k_e.max() <= 2e6 and len(set(k_e)) == 200
    assert {p.delay_steps for p in draws} == {0, 1, 2, 5}
    assert all(type(p.delay_steps) is int and type(p.alpha) is float for p in draws)


def test_bad_overrides_and_invalid_draws_raise_one_line_config_errors():
    sc = CONTACT.get("randomized")
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="unknown contact env field 'mass_scal'"):
        sc.sample(rng, {"mass_scal": 1.0})
    with pytest.raises(ConfigError, match="expected float"):
        sc.sample(rng, {"m0": "heavy"})
    # a range that can produce an invalid parameter set fails on the draw, as before
    bad = Scenario(name="bad", task="contact", description="", defaults=sc.defaults,
                   ranges={"fric_static": Uniform(1.0, 2.0)})
    with pytest.raises(ConfigError, match="fric_static must be >= fric_coulomb"):
        bad.sample(rng)
    # a Choice whose values do not fit the field takes the checked path and names the field
    odd = Scenario(name="odd", task="contact", description="", defaults=sc.defaults,
                   ranges={"delay_steps": Choice((0, 1.5))})
    with pytest.raises(ConfigError, match="delay_steps"):
        for _ in range(50):
            odd.sample(rng)
    assert odd._plans[()] is False


def test_uniform_and_log_uniform_match_numpy_uniform():
    for seed in range(100):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        # equal to the last bit where NumPy's C code does not fuse the multiply-add
        assert Uniform(0.8, 1.2).sample(a) == pytest.approx(b.uniform(0.8, 1.2), rel=1e-15)
        assert LogUniform(5e2, 1e6).sample(a) == pytest.approx(
            np.exp(b.uniform(np.log(5e2), np.log(1e6))), rel=1e-14)


@pytest.mark.parametrize("name", ["randomized", "heldout"])
def test_piezo_episodes_always_have_something_to_do(name):
    """Without the check, some draws have no force reference and a position reference inside
    the load cell all window long: any command that parks the stack there scores 0 (2 of these
    2000 draws of ``randomized``, 22 of ``heldout``)."""
    import dataclasses

    scenario = PIEZO.get(name)
    bare = dataclasses.replace(scenario, has_work=None)
    draws = [bare.sample(np.random.default_rng(s)) for s in range(2000)]
    idle = [s for s, p in enumerate(draws) if not has_work(p)]
    assert len(idle) >= 2
    assert all(has_work(scenario.sample(np.random.default_rng(s))) for s in idle)
    # a draw with work is the same draw as before: only the idle ones are drawn again
    assert all(scenario.sample(np.random.default_rng(s)) == draws[s]
               for s in range(200) if s not in idle)


def test_has_work_reads_the_whole_window():
    p = PIEZO.get("randomized").base({"force_limit": 0.0, "x_load": 19.5e-6,
                                      "time_limit": 4.0, "ref_freq": 0.5})
    import dataclasses

    # x_ref = 20 + cos(0.5 t + phase) um over 4 s (2 rad of phase)
    assert not has_work(dataclasses.replace(p, ref_phase=-1.0))  # cos >= cos(1) = 0.54 inside
    assert has_work(dataclasses.replace(p, ref_phase=2.5))  # passes pi: x_ref down to 19 um
    assert has_work(dataclasses.replace(p, ref_phase=1.5))  # ends at cos(3.5) = -0.94
    assert has_work(dataclasses.replace(p, force_limit=11.5, ref_phase=-1.0))
    assert has_work(dataclasses.replace(p, load_cell=False, ref_phase=-1.0))


def test_a_scenario_whose_every_draw_is_idle_is_one_line():
    # below the lowest reference: 25 - 16 - 4 - 1 - 0.2 = 3.8 um
    over = {"force_limit": 0.0, "x_load": 3.0e-6}
    with pytest.raises(ConfigError, match="nothing to do") as err:
        PIEZO.get("randomized").sample(np.random.default_rng(0), over)
    assert "\n" not in str(err.value)
