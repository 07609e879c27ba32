"""smc_gym.agents.core.stats: hand-computed values, the cases the statistics must not flatter
(catastrophes,
one distinct episode, pairing, training-seed spread, many comparisons), bootstrap properties
and bad input."""

import json
import math

import numpy as np
import pytest
from scipy import stats as scipy_stats

from smc_gym.agents.core import stats

FEW = 400  # resamples where the property does not depend on many


def lognormal_costs(rng: np.random.Generator, n: int, scale: float = 1.0) -> np.ndarray:
    return scale * rng.lognormal(0.0, 0.3, n)


def raises_one_line(match: str, func, *args, **kwargs) -> str:
    with pytest.raises(ValueError, match=match) as excinfo:
        func(*args, **kwargs)
    message = str(excinfo.value)
    assert "\n" not in message
    return message


def catastrophe(rng: np.random.Generator, n: int = 100, share: float = 0.21,
                smc_scale: float = 1.0):
    """An entry equal to the SMC except that it fails on ``share`` of the seeds, costing
    1000-2000 there (a failed episode's cost), where the SMC survives (below 1000)."""
    smc = np.minimum(lognormal_costs(rng, n, smc_scale), 999.0)
    failed = np.zeros(n)
    failed[rng.choice(n, int(round(share * n)), replace=False)] = 1.0
    entry = np.where(failed == 1.0, rng.uniform(1000.0, 2000.0, n), smc)
    return entry, smc, failed


# --- hand-computed values -------------------------------------------------------------------


def test_log_ratios_scores_and_win_shares_by_hand():
    np.testing.assert_array_equal(stats.scores([1.0, 4.0, 2.0], [2.0, 2.0, 2.0]),
                                  [2.0, 0.5, 1.0])
    np.testing.assert_allclose(stats.log_ratios([1.0, 4.0, 2.0], [2.0, 2.0, 2.0]),
                               [math.log(2), -math.log(2), 0.0], atol=1e-15)
    np.testing.assert_array_equal(stats.win_shares([1.0, 4.0, 2.0], [2.0, 2.0, 2.0]),
                                  [1.0, 0.0, 0.5])


def test_compare_by_hand():
    # the SMC costs 2 and 4 on alternate seeds; the entry costs half the SMC's on 6 seeds
    # (ratio 2) and twice on 4 (ratio 1/2)
    smc = np.array([2.0, 4.0] * 5)
    entry = np.concatenate([smc[:6] / 2.0, smc[6:] * 2.0])
    result = stats.compare([entry], [smc], n_resamples=FEW)
    # mean log-ratio (6 log 2 - 4 log 2) / 10 = 0.2 log 2 -> geometric mean 2 ** 0.2
    assert result.score_geomean == pytest.approx(2 ** 0.2, rel=1e-14)
    assert result.log_ratio_mean == pytest.approx(0.2 * math.log(2), rel=1e-14)
    assert (result.wins, result.ties, result.p_improve) == (6, 0, 0.6)
    # the mean costs: 3 for the SMC, (9 + 24) / 10 = 3.3 for the entry -> 0.909, below 1
    # where the geometric mean is above: the entry's bad seeds are expensive
    assert result.mean_ratio == pytest.approx(3 / 3.3, rel=1e-14)
    # worst decile (the tail) of 10 episodes: the single largest cost of each side
    assert (result.cost_worst_decile, result.cost_worst_decile_reference) == (8.0, 4.0)
    assert result.tail_ratio == 0.5 and result.wrecks == 0
    assert (result.n_strata, result.n_episodes, result.distinct_episodes) == (1, 10, 10)
    assert result.deterministic is False and result.failures is None
    assert result.interval_covers == "evaluation noise only"
    assert result.method_claim is False and result.comparisons == 1
    record = result.as_dict()  # the JSON record of results.json
    assert json.loads(json.dumps(record, allow_nan=False)) == record


def test_ties_count_one_half():
    # entry equal on 4 seeds, better on 3, worse on 3: (3 + 0.5 * 4) / 10
    smc = np.arange(1.0, 11.0)
    entry = smc * np.array([1, 1, 1, 1, 0.5, 0.5, 0.5, 2, 2, 2])
    result = stats.compare([entry], [smc], n_resamples=FEW)
    assert (result.wins, result.ties, result.p_improve) == (3, 4, 0.5)


def test_strata_weigh_the_same_and_pool_paired_counts():
    # stratum 0 ratio 2 on its 4 seeds, stratum 1 ratio 1/2 on its 8: each seed weighs the
    # same, so the mean log-ratio is (log 2 - log 2) / 2 = 0 and the share won (1 + 0) / 2
    smc = [np.arange(2.0, 6.0), np.arange(2.0, 10.0)]
    entry = [smc[0] / 2.0, smc[1] * 2.0]
    result = stats.compare(entry, smc, n_resamples=FEW)
    assert result.score_geomean == pytest.approx(1.0, abs=1e-15)
    assert result.p_improve == 0.5 and result.wins == 4
    # pooled, the 8-seed stratum would weigh twice: exp((4 log 2 - 8 log 2) / 12) = 2 ** -1/3
    assert result.episodes_per_stratum == [4, 8] and result.distinct_episodes == 12
    # the tail figure: (mean 3.5 + mean 5.5) / 2 over (1.75 + 11) / 2
    assert result.mean_ratio == pytest.approx(9.0 / 12.75, rel=1e-14)
    # the same data with every cost pinned per stratum is one distinct episode per stratum,
    # counted once each: the entry wins stratum 0's episode only
    pinned = stats.compare([[1.0] * 4, [4.0] * 8], [[2.0] * 4, [2.0] * 8])
    assert pinned.deterministic and (pinned.wins, pinned.distinct_episodes) == (1, 2)


def test_holm_against_a_hand_example():
    # m = 4, sorted 0.005, 0.01, 0.03, 0.04 -> 4 * 0.005 = 0.02, 3 * 0.01 = 0.03,
    # 2 * 0.03 = 0.06, max(0.06, 1 * 0.04) = 0.06 (the adjusted values never decrease)
    adjusted = stats.holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02], rtol=1e-12)
    # at 5 %: only the two smallest are rejected, though 0.03 and 0.04 are each below 0.05
    assert [p < 0.05 for p in adjusted] == [True, False, False, True]
    assert stats.holm([0.5, 0.9]) == [1.0, 1.0]  # capped at 1
    assert stats.holm([]) == []
    assert stats.holm([0.2]) == [0.2]


def test_bootstrap_p_value_by_hand():
    # 3 of 9 resampled values <= 0, 6 >= 0: 2 * (1 + 3) / (9 + 1)
    assert stats.bootstrap_p_value([-2, -1, 0, 1, 2, 3, 4, 5, 6]) == pytest.approx(0.8)
    assert stats.bootstrap_p_value([1.0] * 9) == pytest.approx(0.2)  # the floor 2 / (B + 1)
    assert stats.bootstrap_p_value([0.0] * 9) == 1.0


# --- what the reviewer found ------------------------------------------------------------------


def test_pairing_an_entry_that_wins_98_of_100_seeds_by_a_hair(rng):
    # wide spread between seeds, a hair between the controllers: unpaired (Mann-Whitney over
    # all seed pairs) this read 0.5; paired it is the 98 % of seeds won
    smc = rng.lognormal(0.0, 1.0, 100)
    entry = smc * (1.0 - 1e-4)
    entry[[3, 57]] = smc[[3, 57]] * 1.5
    result = stats.compare([entry], [smc])
    assert result.wins == 98 and result.p_improve == 0.98
    assert 0.94 <= result.p_improve_ci[0] < 0.98 < result.p_improve_ci[1] <= 1.0
    unpaired = np.mean(entry[:, None] < smc[None, :])
    assert abs(unpaired - 0.5) < 0.05  # what the old statistic said
    # and the mirror image: losing 98 of 100 seeds reads 0.02, never 0.42
    assert stats.compare([smc], [entry]).p_improve == pytest.approx(0.02)


@pytest.mark.parametrize("smc_scale", [1.0, 900.0])
@pytest.mark.parametrize("with_flags", [True, False])
def test_an_entry_that_fails_on_21_percent_of_seeds_is_worse(rng, smc_scale, with_flags):
    # the IQM cut the failures off and read 1.000; the geometric mean (and, with the flags,
    # the failure rule) must not; smc_scale 900 puts the SMC's costs just below a failure's
    entry, smc, failed = catastrophe(rng, smc_scale=smc_scale)
    flags = {"entry_failed": [failed], "smc_failed": [np.zeros(100)]} if with_flags else {}
    result = stats.compare([entry], [smc], **flags)
    assert result.verdict == "worse"
    assert result.score_geomean < 1 / (1 + stats.MIN_EFFECT)
    assert result.score_ci[1] < 1 and result.p_value < 0.001
    assert result.mean_ratio < 1
    assert result.wins == 0 and result.ties == 79
    assert scipy_stats.trim_mean(smc / entry, 0.25) == 1.0  # what the IQM said
    if with_flags:
        assert (result.failures, result.failures_reference) == (21, 0)
        assert result.failures_entry_only == 21
    # and it stays worse in a family of many comparisons
    others = [stats.compare([lognormal_costs(rng, 100)], [lognormal_costs(rng, 100)],
                            n_resamples=FEW) for _ in range(47)]
    stats.apply_holm([result, *others])
    assert result.comparisons == 48 and result.verdict == "worse"


def test_an_entry_that_fails_where_the_smc_does_not_is_never_better(rng):
    # half the SMC's cost on 99 seeds, but it fails on one where the SMC survives: the score
    # test alone would say better
    smc = lognormal_costs(rng, 100)
    entry = smc / 2.0
    entry[10] = 1500.0
    failed, smc_failed = np.zeros(100), np.zeros(100)
    failed[10] = 1.0
    without_flags = stats.compare([entry], [smc])
    assert without_flags.score_ci[0] > 1.5  # the typical score alone is far better
    assert without_flags.verdict == stats.BETTER_WORSE_TAIL  # the tail sees the episode
    result = stats.compare([entry], [smc], entry_failed=[failed], smc_failed=[smc_failed])
    assert result.verdict == "worse" and "fails on 1 episode" in result.verdict_reason
    stats.apply_holm([result])
    assert result.verdict == "worse"
    # the same on a suite with one distinct episode
    one = stats.compare([[1500.0] * 10], [[3.0] * 10], entry_failed=[[1.0] * 10],
                        smc_failed=[[0.0] * 10])
    assert one.verdict == "worse" and one.failures == 1
    # the SMC failing where the entry does not is no such rule: the score decides
    smc[20], smc_failed[20] = 1500.0, 1.0
    spared = stats.compare([smc / 2.0], [smc], entry_failed=[np.zeros(100)],
                           smc_failed=[smc_failed])
    assert spared.failures_reference_only == 1 and spared.verdict == "better"


def test_one_distinct_episode_is_n_1_without_interval_or_test():
    # a suite that samples nothing: 100 seeds, one episode; a 0.2 % difference
    result = stats.compare([[0.998] * 100], [[1.0] * 100])
    assert result.deterministic is True and result.distinct_episodes == 1
    assert result.score_geomean == pytest.approx(1 / 0.998, rel=1e-14)
    assert result.score_ci is None and result.p_improve_ci is None
    assert result.p_value is None and result.p_holm is None
    assert result.verdict == "n = 1" and result.comparisons == 0
    assert (result.wins, result.p_improve) == (1, 1.0)  # 1 of 1, not 100 of 100
    # three training seeds, each deterministic: one distinct episode per seed
    three = stats.compare([[1.0] * 10, [2.0] * 10, [0.5] * 10], [[1.0] * 10] * 3,
                          entry_failed=[[0.0] * 10] * 3, smc_failed=[[0.0] * 10] * 3)
    assert three.deterministic is True and three.distinct_episodes == 3
    assert (three.wins, three.ties, three.failures) == (1, 1, 0)
    assert three.verdict == "n = 1"
    # untested cells stay out of a family
    family = stats.apply_holm([result, three])
    assert family["comparisons"] == 0 and result.verdict == three.verdict == "n = 1"
    # one seed that differs is a sample again
    varied = [1.0] * 100
    varied[7] = 1.1
    assert stats.compare([[0.998] * 100], [varied], n_resamples=FEW).deterministic is False


def test_training_seed_spread_widens_the_two_level_interval(rng):
    # three training seeds at ratios 0.9, 1.0 and 1.1 on every episode: resampling only the
    # episodes within each seed gives a zero-width interval; the two-level bootstrap does not
    smc = lognormal_costs(rng, 100)
    strata = [smc / r for r in (0.9, 1.0, 1.1)]
    result = stats.compare(strata, [smc] * 3)
    low, high = result.score_ci
    assert low < 0.95 and high > 1.05
    # the extremes are "all three draws the same seed" (1/27 > 2.5 % each)
    assert low == pytest.approx(0.9, rel=1e-12) and high == pytest.approx(1.1, rel=1e-12)
    assert result.verdict == "no difference" and result.p_value > 0.5
    assert result.interval_covers == "training seeds and evaluation episodes"
    # three seeds agreeing on 1.0 give a narrow interval
    same = stats.compare([smc, smc.copy(), smc.copy()], [smc] * 3)
    assert same.score_ci == [1.0, 1.0]


def test_two_level_widens_with_the_training_seed_spread(rng):
    smc = lognormal_costs(rng, 50)

    def width(spread: float) -> float:
        ratios = 1.0 + spread * np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
        noisy = [smc / r * rng.lognormal(0.0, 0.05, 50) for r in ratios]
        low, high = stats.compare(noisy, [smc] * 5, n_resamples=2000).score_ci
        return high - low

    assert width(0.0) < width(0.05) < width(0.2)


def test_method_claim_needs_five_training_seeds(rng):
    smc = lognormal_costs(rng, 10)
    assert stats.MIN_TRAINING_SEEDS == 5
    assert stats.compare([smc * 0.9] * 4, [smc] * 4, n_resamples=FEW).method_claim is False
    assert stats.compare([smc * 0.9] * 5, [smc] * 5, n_resamples=FEW).method_claim is True


def test_many_comparisons_need_holm_and_the_minimum_effect(rng):
    smc = lognormal_costs(rng, 100)
    # a 0.5 % gain on every seed is certain, but below the 1 % margin the test is against
    tiny = stats.compare([smc / 1.005], [smc])
    assert tiny.score_ci[0] > 1.004
    assert tiny.p_value == 1.0 and tiny.verdict == "no difference"
    assert "1% margin" in tiny.verdict_reason
    # a clear 20 % gain passes Holm over 48 comparisons; a borderline one does not
    clear = stats.compare([smc / 1.2], [smc])
    noise = rng.lognormal(0.0, 0.25, 100)
    borderline = stats.compare([smc * noise / noise.mean() / 1.05], [smc])
    # alone (the noise spreads its costs, so its tail is worse than the SMC's)
    assert borderline.p_value < 0.05 and borderline.verdict == stats.BETTER_WORSE_TAIL
    nulls = [stats.compare([lognormal_costs(rng, 100)], [lognormal_costs(rng, 100)],
                           n_resamples=FEW) for _ in range(46)]
    family = stats.apply_holm([clear, borderline, *nulls])
    assert family["comparisons"] == 48 and family["correction"] == "holm"
    assert clear.verdict == "better" and clear.comparisons == 48
    assert borderline.p_holm == pytest.approx(
        stats.holm([r.p_value for r in (clear, borderline, *nulls)])[1])
    assert borderline.p_holm >= 0.05 and borderline.verdict == "no difference"
    assert family["verdicts"]["better"] == 1


def test_a_repeated_test_counts_once_in_the_family(rng):
    """Two budgets whose searches chose one config give rows with the same costs on the same
    seeds against the same reference costs: one test, one hypothesis. Counted once, the
    other tests do not pay for the copy (under Holm, copies of a test with a larger p-value
    raise every smaller one's multiplier); a test that differs in any cost, any flag or any
    setting is a test of its own, even at the same p-value."""
    smc = lognormal_costs(rng, 100)
    noise = rng.lognormal(0.0, 0.25, 100)
    borderline = [smc * noise / noise.mean() / 1.06]
    nulls = [[lognormal_costs(rng, 100)] for _ in range(10)]
    clear = [smc / 1.2]

    def family(copies: int = 0):
        rows = [stats.compare(borderline, [smc]), stats.compare(clear, [smc]),
                *(stats.compare(n, [smc], n_resamples=FEW) for n in nulls),
                *(stats.compare(nulls[0], [smc], n_resamples=FEW) for _ in range(copies))]
        return rows, stats.apply_holm(rows)

    rows, one = family()
    copies, two = family(20)
    # twenty copies of a null test add no test: every p_holm and verdict is as without them
    assert one["comparisons"] == two["comparisons"] == 12 and two["rows_tested"] == 32
    assert [r.p_holm for r in copies[:12]] == [r.p_holm for r in rows]
    assert [r.verdict for r in copies[:12]] == [r.verdict for r in rows]
    assert {r.p_holm for r in copies[12:]} == {copies[2].p_holm}
    assert all(r.comparisons == 12 for r in copies)
    assert rows[0].p_holm < 0.05 and rows[0].verdict == stats.BETTER_WORSE_TAIL
    # counted 21 times (keys dropped, as in an older results.json, which has none) they
    # would cost the borderline test its verdict
    for r in copies:
        r.test_key = None
    stats.apply_holm(copies)
    assert copies[0].comparisons == 32 and copies[0].p_holm >= 0.05
    assert copies[0].verdict == "no difference"
    # a gaming attempt: tests at the same p-value (the bootstrap's floor) with other data are
    # not merged; nor are the same data with a failure flag, or with another setting
    floor = [stats.compare([smc / 1.3], [smc]), stats.compare([smc / 1.4], [smc]),
             stats.compare([smc / 1.3], [smc], entry_failed=[[0.0] * 100],
                           smc_failed=[[0.0] * 100]),
             stats.compare([smc / 1.3], [smc], seed=1)]
    assert len({r.p_value for r in floor}) == 1 and len({r.test_key for r in floor}) == 4
    assert stats.apply_holm(floor)["comparisons"] == 4
    # one value changed in one stratum is another test
    other = [borderline[0].copy()]
    other[0][7] *= 1.0 + 1e-12
    assert stats.compare(other, [smc]).test_key != rows[0].test_key
    # the key survives the JSON record
    back = stats.Comparison.from_dict(json.loads(json.dumps(rows[1].as_dict())))
    assert back.test_key == rows[1].test_key


def test_a_large_family_gets_the_resamples_its_size_needs(rng):
    """With B = 9999 the bootstrap's floor 2e-4 times 258 tests exceeds 5 %: no cell of a
    report that large could pass Holm, however clear. resamples_for raises B until a cell at the
    floor passes the first step with a margin of 2; a clear effect then passes."""
    assert stats.resamples_for(10) == stats.DEFAULT_N_RESAMPLES == 9999
    assert stats.resamples_for(125) == 9999 and stats.resamples_for(126) == 19999
    assert stats.resamples_for(258) == 29999
    for m in (1, 100, 258, 1000, 5000):
        b = stats.resamples_for(m)
        assert m * 2.0 / (b + 1) <= 0.025 and (b + 1) % 10000 == 0
    smc = lognormal_costs(rng, 100)
    clear = [stats.compare([smc / 1.3], [smc], n_resamples=b) for b in (9999, 29999)]
    nulls = [stats.compare([lognormal_costs(rng, 100)], [lognormal_costs(rng, 100)],
                           n_resamples=FEW) for _ in range(257)]
    stats.apply_holm([clear[0], *nulls])
    assert clear[0].p_value == clear[0].p_floor and clear[0].verdict == "no difference"
    stats.apply_holm([clear[1], *nulls])
    assert clear[1].p_holm < 0.05 and clear[1].verdict == "better"


def test_the_reference_against_itself():
    costs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    result = stats.compare([costs], [costs], entry_failed=[[0.0] * 10], smc_failed=[[0.0] * 10],
                           reference=True)
    assert (result.score_geomean, result.score_ci) == (1.0, [1.0, 1.0])
    assert (result.p_improve, result.p_value, result.verdict) == (0.5, None,
                                                                           "reference")
    family = stats.apply_holm([result])
    assert family["comparisons"] == 0 and result.verdict == "reference"


# --- bootstrap properties -------------------------------------------------------------------


def test_one_stratum_interval_is_scipys_paired_percentile_bootstrap(rng):
    entry, smc = lognormal_costs(rng, 30), lognormal_costs(rng, 30, scale=1.2)
    result = stats.compare([entry], [smc], n_resamples=FEW, seed=5)
    d = np.log(smc) - np.log(entry)
    expected = scipy_stats.bootstrap((d,), np.mean, n_resamples=FEW, method="percentile",
                                     rng=np.random.default_rng(5))
    ci = expected.confidence_interval
    assert result.score_ci == [math.exp(ci.low), math.exp(ci.high)]
    assert result.p_value == stats.margin_p_value(expected.bootstrap_distribution,
                                                     math.log1p(stats.MIN_EFFECT))
    # pairing: the share won is resampled on the same episode indices (same seed, same n)
    picks = np.random.default_rng(5).integers(0, 30, (FEW, 30))
    shares = ((entry < smc)[picks]).mean(axis=1)
    np.testing.assert_allclose(result.p_improve_ci, np.quantile(shares, [0.025, 0.975]),
                               rtol=1e-12)


def test_two_level_bootstrap_matches_a_brute_force_loop(rng):
    """The two-level bootstrap against the same resampling written as a loop over resamples
    with the documented random stream (strata first, then uniforms per resample)."""
    n_resamples, seed = 300, 3
    entry = [lognormal_costs(rng, 5), lognormal_costs(rng, 7, 2.0), lognormal_costs(rng, 6)]
    smc = [lognormal_costs(rng, 5, 1.1), lognormal_costs(rng, 7, 1.5), lognormal_costs(rng, 6)]
    d = [np.log(s) - np.log(e) for e, s in zip(entry, smc)]
    w = [(e < s) + 0.5 * (e == s) for e, s in zip(entry, smc)]

    draw = np.random.default_rng(seed)
    strata = draw.integers(0, 3, (n_resamples, 3))
    expected = np.empty((2, n_resamples))
    for b in range(n_resamples):
        u = draw.random((3, 7))
        means_d, means_w = [], []
        for j, k in enumerate(strata[b]):
            n = len(d[k])
            picks = np.floor(u[j, :n] * n).astype(int)
            means_d.append(d[k][picks].mean())
            means_w.append(w[k][picks].mean())
        expected[:, b] = np.mean(means_d), np.mean(means_w)
    ours = stats.two_level_bootstrap([np.vstack([x, y]) for x, y in zip(d, w)],
                                     n_resamples=n_resamples, seed=seed)
    np.testing.assert_allclose(ours, expected, rtol=1e-12, atol=1e-15)

    result = stats.compare(entry, smc, n_resamples=n_resamples, seed=seed)
    low, high = np.quantile(expected[0], [0.025, 0.975])
    np.testing.assert_allclose(result.score_ci, [math.exp(low), math.exp(high)], rtol=1e-12)
    np.testing.assert_allclose(result.p_improve_ci,
                               np.quantile(expected[1], [0.025, 0.975]), rtol=1e-12)
    assert result.p_value == stats.margin_p_value(expected[0], math.log1p(stats.MIN_EFFECT))


def test_crossed_bootstrap_matches_a_brute_force_loop(rng):
    """Strata on the same evaluation seeds: each resample draws the training seeds, then one
    set of evaluation seeds shared by all of them (one row of uniforms per resample)."""
    n_resamples, seed, n = 300, 4, 8
    smc = lognormal_costs(rng, n)
    entry = [smc * rng.lognormal(0.0, 0.3, n) for _ in range(3)]
    d = [np.log(smc) - np.log(e) for e in entry]
    draw = np.random.default_rng(seed)
    strata = draw.integers(0, 3, (n_resamples, 3))
    expected = np.empty(n_resamples)
    for b in range(n_resamples):
        picks = np.floor(draw.random(n) * n).astype(int)
        expected[b] = np.mean([d[k][picks].mean() for k in strata[b]])
    ours = stats.two_level_bootstrap([x[None, :] for x in d], n_resamples=n_resamples,
                                     seed=seed, crossed=True)
    np.testing.assert_allclose(ours[0], expected, rtol=1e-12, atol=1e-15)
    raises_one_line("one size", stats.two_level_bootstrap, [np.ones((1, 3)), np.ones((1, 4))],
                    crossed=True)


def test_copies_of_one_training_seed_do_not_narrow_the_crossed_interval(rng):
    """Five copies of one seed are one seed: the crossed interval is that seed's, and the
    seed-level test has nothing to test (no spread between seeds)."""
    smc = lognormal_costs(rng, 100)
    entry = smc * rng.lognormal(-0.05, 0.3, 100)
    one = stats.compare([entry], [smc])
    five = stats.compare([entry] * 5, [smc] * 5)
    width = [math.log(r.score_ci[1] / r.score_ci[0]) for r in (one, five)]
    assert width[1] == pytest.approx(width[0], rel=0.1)  # nested gave width[0] / sqrt(5)
    assert five.seed_p == 1.0 and five.seed_ci is None


def test_same_input_same_result_bit_for_bit(rng):
    for n_strata in (1, 3):
        entry = [lognormal_costs(rng, 15) for _ in range(n_strata)]
        smc = [lognormal_costs(rng, 15) for _ in range(n_strata)]
        first = stats.compare(entry, smc, n_resamples=FEW, seed=7)
        again = stats.compare([e.copy() for e in entry], [s.copy() for s in smc],
                              n_resamples=FEW, seed=7)
        assert json.dumps(again.as_dict()) == json.dumps(first.as_dict())
        other = stats.compare(entry, smc, n_resamples=FEW, seed=8)
        assert other.score_ci != first.score_ci
        assert other.score_geomean == first.score_geomean


def test_the_two_level_stream_does_not_depend_on_the_chunk_size(rng, monkeypatch):
    values = [np.vstack([lognormal_costs(rng, 40), lognormal_costs(rng, 40)])
              for _ in range(3)]
    whole = stats.two_level_bootstrap(values, n_resamples=500, seed=1)
    monkeypatch.setattr(stats, "_CHUNK_VALUES", 7 * 3 * 40)  # 7 resamples per chunk
    np.testing.assert_array_equal(stats.two_level_bootstrap(values, n_resamples=500, seed=1),
                                  whole)


def test_interval_contains_point_estimate_and_narrows_with_episodes(rng):
    def result(n: int) -> dict:
        return stats.compare([lognormal_costs(rng, n)], [lognormal_costs(rng, n, 1.2)],
                             n_resamples=1000)

    few, many = result(20), result(500)
    for r in (few, many):
        assert r.score_ci[0] < r.score_geomean < r.score_ci[1]
        assert 0.0 <= r.p_improve_ci[0] < r.p_improve < r.p_improve_ci[1] <= 1.0

    def width(r: stats.Comparison, key: str) -> float:
        low, high = getattr(r, key)
        return high - low

    # the width goes roughly as 1 / sqrt(n): 25 times the episodes -> about a fifth
    assert width(many, "score_ci") < width(few, "score_ci") / 2.5
    assert width(many, "p_improve_ci") < width(few, "p_improve_ci") / 2.5


def test_symmetric_in_better_and_worse(rng):
    entry, smc = lognormal_costs(rng, 40), lognormal_costs(rng, 40, scale=1.3)
    forward = stats.compare([entry], [smc], n_resamples=FEW)
    backward = stats.compare([smc], [entry], n_resamples=FEW)
    assert forward.score_geomean * backward.score_geomean == pytest.approx(1.0)
    assert forward.p_improve + backward.p_improve == pytest.approx(1.0)


# --- bad input ------------------------------------------------------------------------------


def test_fewer_than_ten_episodes_rejected():
    message = raises_one_line("at least 10", stats.compare, [[1.0] * 4, [1.0] * 5],
                              [[2.0] * 4, [2.0] * 5])
    assert "9" in message


def test_mismatched_strata_rejected():
    raises_one_line("stratum 1 has 6 entry episodes but 5 SMC", stats.compare,
                    [[1.0] * 6, [1.0] * 6], [[2.0] * 6, [2.0] * 5])
    raises_one_line("same strata", stats.compare, [[1.0] * 6, [1.0] * 6], [[2.0] * 12])
    raises_one_line("same strata", stats.paired_bootstrap, [[1.0] * 6, [1.0] * 6],
                    [[2.0] * 12])
    raises_one_line("same seeds", stats.scores, [1.0, 2.0], [1.0, 2.0, 3.0])
    raises_one_line("at least 2 episodes", stats.paired_bootstrap, [[1.0, 2.0], [3.0]],
                    [[1.0, 2.0], [1.0]])


@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf])
def test_negative_or_non_finite_costs_rejected(bad):
    entry = [[1.0] * 6, [1.0] * 6]
    entry[1][4] = bad
    smc = [[2.0] * 6, [2.0] * 6]
    message = raises_one_line("entry cost must be finite and >= 0", stats.compare, entry, smc)
    assert "stratum 1 episode 4" in message
    raises_one_line("SMC cost must be finite and >= 0", stats.compare, smc, entry)
    raises_one_line("finite and >= 0", stats.scores, entry[1], smc[1])
    raises_one_line("finite and >= 0", stats.log_ratios, entry[1], smc[1])
    raises_one_line("finite and >= 0", stats.paired_bootstrap, entry[1], smc[1])


def test_a_cost_of_zero_is_the_floor_and_ties_there_are_ties(rng):
    """A piezo episode with nothing to do scores exactly 0 for a parked controller; compared
    at the floor it neither raises nor wins by an infinite ratio."""
    smc = lognormal_costs(rng, 100)
    entry = smc.copy()
    entry[:2] = 0.0
    result = stats.compare([entry], [smc])
    assert math.isfinite(result.score_geomean) and result.wins == 2
    both = stats.compare([np.r_[0.0, 0.0, smc[2:]]], [np.r_[0.0, 0.0, smc[2:]]])
    assert both.ties == 100 and both.score_geomean == 1.0
    assert stats.mean_log_cost([0.0, 1.0]) == pytest.approx(math.log(stats.COST_FLOOR) / 2)


def test_bad_failure_flags_rejected():
    costs = [[1.0] * 10]
    raises_one_line("both entry_failed and smc_failed", stats.compare, costs, costs,
                    entry_failed=[[0.0] * 10])
    raises_one_line("entry_failed must have the costs' shape", stats.compare, costs, costs,
                    entry_failed=[[0.0] * 9], smc_failed=[[0.0] * 10])
    raises_one_line("smc_failed must hold 0 or 1", stats.compare, costs, costs,
                    entry_failed=[[0.0] * 10], smc_failed=[[0.5] * 10])


def test_other_bad_input_rejected():
    costs = [[1.0] * 5 + [2.0] * 5]
    raises_one_line("confidence", stats.compare, costs, costs, confidence=95)
    raises_one_line("n_resamples", stats.compare, costs, costs, n_resamples=0)
    raises_one_line("n_resamples", stats.two_level_bootstrap, [[1.0, 2.0]], n_resamples=1.5)
    raises_one_line("alpha", stats.compare, costs, costs, alpha=5)
    raises_one_line("min_effect", stats.compare, costs, costs, min_effect=-0.1)
    raises_one_line(r"p-values must be in \[0, 1\]", stats.holm, [0.1, 1.5])
    raises_one_line(r"p-values must be in \[0, 1\]", stats.holm, [np.nan])
    raises_one_line("1-D", stats.holm, [[0.1, 0.2]])
    raises_one_line("alpha", stats.apply_holm, [], alpha=0.0)
    raises_one_line("non-empty finite", stats.bootstrap_p_value, [])
    raises_one_line("shape", stats.two_level_bootstrap, [np.ones((2, 3)), np.ones((1, 3))])


# --- constructed cases a verdict must not be fooled by ----------------------------------------


def test_a_better_geometric_mean_with_one_wreck_at_the_ceiling_is_not_better(rng):
    smc = lognormal_costs(rng, 100)
    entry = smc / 1.3
    entry[7] = 1000.0  # the cost ceiling of a surviving episode
    result = stats.compare([entry], [smc])
    assert result.score_ci[0] > 1.0 and result.p_value < 0.05  # typical: better
    assert result.verdict == stats.BETTER_WORSE_TAIL
    assert result.wrecks == 1 and result.tail_ratio < 0.5
    assert "tail ratio" in result.verdict_reason
    # without the wreck it is better, its tail too
    entry[7] = smc[7] / 1.3
    clean = stats.compare([entry], [smc])
    assert clean.verdict == "better" and clean.tail_ratio_ci[0] > 1.0


def test_chattering_on_a_tenth_of_the_seeds_is_not_better(rng):
    """2.3x better on 91 seeds, about 190 on the 9 where the SMC costs 2.45: the mean cost is
    tens of times the SMC's."""
    smc = np.full(100, 2.45) * rng.lognormal(0.0, 0.1, 100)
    entry = smc / 2.33
    entry[:9] = 190.0
    result = stats.compare([entry], [smc])
    assert result.score_geomean > 1.3 and result.mean_ratio < 0.2
    assert result.verdict == stats.BETTER_WORSE_TAIL and result.wrecks == 9


def test_failing_at_the_first_step_where_the_smc_fails_at_its_last_is_worse(rng):
    from smc_gym.metrics import failure_cost

    smc = lognormal_costs(rng, 100)
    entry = smc / 1.2
    smc[:10], entry[:10] = failure_cost(1000, 1000), failure_cost(1, 1000)
    flags = np.zeros(100)
    flags[:10] = 1.0
    result = stats.compare([entry], [smc], entry_failed=[flags], smc_failed=[flags])
    assert (result.failures, result.failures_reference) == (10, 10)
    assert result.failures_entry_only == 10 and result.verdict == "worse"
    # failing later than the SMC is the reference's failure, not the entry's
    late = stats.compare([smc], [entry], entry_failed=[flags], smc_failed=[flags])
    assert late.failures_entry_only == 0 and late.failures_reference_only == 10


def test_five_agreeing_seeds_need_the_seed_level_test(rng):
    """Each training seed's agent is 0-10 % worse on every episode: the pooled bootstrap says
    worse (p < 0.01), the t-test over the five seeds does not."""
    smc = rng.lognormal(0, 0.5, 100)
    entry = [smc / r for r in (0.90, 0.96, 1.0, 0.97, 0.93)]
    result = stats.compare(entry, [smc] * 5)
    assert result.p_value < 0.01 and result.seed_p > 0.05
    assert result.verdict == "no difference" and "t-test" in result.verdict_reason
    assert result.seed_ci[0] < result.score_geomean < result.seed_ci[1] < 1.001
    assert len(result.seed_scores) == 5


def test_float_noise_does_not_make_a_suite_testable():
    """Costs that differ in the 7th digit, or by 0.1 %, are one episode: no interval, no
    verdict, whatever the number of episodes."""
    base = 0.008194
    for n in (10, 16, 100):
        smc = base * (1 + 1e-7 * np.arange(n))
        entry = 2 * smc
        result = stats.compare([entry], [smc])
        assert result.deterministic is True and result.verdict == "n = 1"
    smc = 1.18 * (1 + 1e-3 * np.linspace(0, 1, 100))
    assert stats.compare([smc / 1.0100025], [smc]).verdict == "n = 1"
    # a spread of the minimum effect or more is a sample
    smc = 1.18 * (1 + 0.02 * np.linspace(0, 1, 100))
    assert stats.compare([smc / 1.2], [smc]).deterministic is False


def test_one_outlier_seed_cannot_carry_a_tiny_gain_past_the_margin(rng):
    smc = lognormal_costs(rng, 100)
    entry = smc / 1.001
    entry[3] = smc[3] / 3.0  # one seed 3x better: the mean log-ratio crosses log(1.01)
    result = stats.compare([entry], [smc])
    assert result.log_ratio_mean > math.log1p(stats.MIN_EFFECT)
    assert stats.bootstrap_p_value(  # against 0 the bootstrap is sure
        stats.paired_bootstrap([entry], [smc]).log_ratio.low * np.ones(3)) < 1
    assert result.p_value > 0.05 and result.verdict == "no difference"
