"""agents.stats: hand-computed values, bootstrap properties, and bad input."""

import json

import numpy as np
import pytest
from scipy import stats as scipy_stats

from agents import stats

FEW = 200  # resamples where the property does not depend on many


def lognormal_costs(rng: np.random.Generator, n: int, scale: float = 1.0) -> np.ndarray:
    return scale * rng.lognormal(0.0, 0.3, n)


def raises_one_line(match: str, func, *args, **kwargs) -> str:
    with pytest.raises(ValueError, match=match) as excinfo:
        func(*args, **kwargs)
    message = str(excinfo.value)
    assert "\n" not in message
    return message


# --- hand-computed values -------------------------------------------------------------------


def test_iqm_by_hand():
    # 8 values: cut int(0.25 * 8) = 2 from each end -> mean of [3, 4, 5, 6]
    assert stats.iqm([1, 2, 3, 4, 5, 6, 7, 8]) == 4.5
    assert stats.iqm([8, 1, 7, 2, 6, 3, 5, 4]) == 4.5
    # the cut ends do not matter, however extreme
    assert stats.iqm([-1000, 2, 3, 4, 5, 6, 7, 1e9]) == 4.5
    # 10 values: cut int(2.5) = 2 from each end -> mean of 3..8
    assert stats.iqm(np.arange(1, 11)) == 5.5


def test_scores_are_smc_over_entry():
    np.testing.assert_array_equal(stats.scores([1.0, 4.0, 2.0], [2.0, 2.0, 2.0]),
                                  [2.0, 0.5, 1.0])


def test_probability_of_improvement_by_hand_unpaired():
    # entry X = [1, 2, 3], SMC Y = [2, 4, 5, 6]; pairs with x < y:
    # x=1: 2,4,5,6 (4); x=2: 4,5,6 (3) and a tie with 2 (0.5); x=3: 4,5,6 (3) -> 10.5 of 12
    result = stats.probability_of_improvement([1.0, 2.0, 3.0], [2.0, 4.0, 5.0, 6.0],
                                              paired=False, n_resamples=FEW)
    assert result.value == pytest.approx(10.5 / 12, abs=1e-15)
    # ties count one half: X = [1, 1], Y = [1, 2] -> (tie, win, tie, win) = 3 of 4
    result = stats.probability_of_improvement([1.0, 1.0], [1.0, 2.0], paired=False,
                                              n_resamples=FEW)
    assert result.value == 0.75


def test_probability_of_improvement_by_hand_paired_strata():
    # pooled over strata: X = [1, 3, 5, 7], Y = [2, 2, 6, 7]
    # x=1: 2,2,6,7 (4); x=3: 6,7 (2); x=5: 6,7 (2); x=7: tie with 7 (0.5) -> 8.5 of 16
    result = stats.probability_of_improvement([[1.0, 3.0], [5.0, 7.0]],
                                              [[2.0, 2.0], [6.0, 7.0]], n_resamples=FEW)
    assert result.value == 8.5 / 16


def test_probability_of_improvement_direction():
    smc = np.arange(1.0, 11.0)
    better = stats.probability_of_improvement(smc / 100.0, smc, n_resamples=FEW)
    worse = stats.probability_of_improvement(smc * 100.0, smc, n_resamples=FEW)
    assert (better.value, better.low, better.high) == (1.0, 1.0, 1.0)
    assert (worse.value, worse.low, worse.high) == (0.0, 0.0, 0.0)


def test_compare_by_hand():
    # SMC costs 2 everywhere; the entry costs 1 on 6 seeds (score 2) and 4 on 4 (score 0.5).
    entry = [1.0] * 6 + [4.0] * 4
    smc = [2.0] * 10
    result = stats.compare([entry], [smc], n_resamples=FEW)
    # sorted scores [0.5 x4, 2 x6], cut 2 each end -> [0.5, 0.5, 2, 2, 2, 2] -> 9 / 6
    assert result["score_iqm"] == 1.5
    assert result["wins"] == 6
    # 6 entry episodes beat all 10 SMC episodes, 4 beat none -> 60 of 100 pairs
    assert result["p_improve"] == 0.6
    assert (result["n_strata"], result["n_episodes"]) == (1, 10)
    assert json.loads(json.dumps(result, allow_nan=False)) == result
    assert isinstance(result["significant"], bool)


def test_significant_when_score_interval_excludes_one(rng):
    smc = lognormal_costs(rng, 20)
    better = stats.compare([smc / 2.0], [smc], n_resamples=FEW)
    worse = stats.compare([smc * 2.0], [smc], n_resamples=FEW)
    assert better["score_ci"][0] > 1 and better["significant"] is True
    assert worse["score_ci"][1] < 1 and worse["significant"] is True
    # the entry is 10 % better on half the seeds and 10 % worse on the other half
    mixed = stats.compare([smc * np.tile([0.9, 1.1], 10)], [smc], n_resamples=FEW)
    assert mixed["score_ci"][0] < 1 < mixed["score_ci"][1] and mixed["significant"] is False


# --- bootstrap properties -------------------------------------------------------------------


def test_interval_contains_point_estimate(rng):
    entry = [lognormal_costs(rng, 30) for _ in range(3)]
    smc = [lognormal_costs(rng, 30, scale=1.2) for _ in range(3)]
    score = stats.iqm_ci([stats.scores(e, s) for e, s in zip(entry, smc)], n_resamples=FEW)
    assert score.low < score.value < score.high
    improvement = stats.probability_of_improvement(entry, smc, n_resamples=FEW)
    assert 0.0 <= improvement.low < improvement.value < improvement.high <= 1.0


def test_interval_narrows_with_more_episodes(rng):
    def widths(n: int) -> tuple[float, float]:
        entry, smc = lognormal_costs(rng, n), lognormal_costs(rng, n, scale=1.2)
        result = stats.compare([entry], [smc], n_resamples=500)
        (score_low, score_high), (p_low, p_high) = result["score_ci"], result["p_improve_ci"]
        return score_high - score_low, p_high - p_low

    few_score, few_p = widths(20)
    many_score, many_p = widths(500)
    # the width goes roughly as 1 / sqrt(n): 25 times the episodes -> about a fifth
    assert many_score < few_score / 2.5
    assert many_p < few_p / 2.5


def test_same_seed_same_result_bit_for_bit(rng):
    entry = [lognormal_costs(rng, 15) for _ in range(2)]
    smc = [lognormal_costs(rng, 15) for _ in range(2)]
    first = stats.compare(entry, smc, n_resamples=FEW, seed=7)
    assert stats.compare(entry, smc, n_resamples=FEW, seed=7) == first
    other = stats.compare(entry, smc, n_resamples=FEW, seed=8)
    assert other["score_ci"] != first["score_ci"]
    assert other["score_iqm"] == first["score_iqm"]


def test_all_equal_data_gives_zero_width_interval():
    score = stats.iqm_ci([[0.1] * 5, [0.1] * 7], n_resamples=FEW)
    assert not np.isnan(score).any()
    assert score.low == score.value == score.high
    result = stats.compare([[3.0] * 6, [3.0] * 6], [[3.0] * 6, [3.0] * 6], n_resamples=FEW)
    assert result["score_iqm"] == 1.0 and result["score_ci"] == [1.0, 1.0]
    assert result["p_improve"] == 0.5 and result["p_improve_ci"] == [0.5, 0.5]
    assert result["wins"] == 0 and result["significant"] is False


def test_strata_are_resampled_apart():
    # stratum A in [1, 1.1], stratum B in [100, 101], 8 values each. Every stratified resample
    # holds 8 of each, so its pooled IQM (the 8 middle of 16) is the mean of A's 4 largest and
    # B's 4 smallest. An unstratified bootstrap mixes e.g. 10 A + 6 B and lands far outside.
    low_stratum = np.linspace(1.0, 1.1, 8)
    high_stratum = np.linspace(100.0, 101.0, 8)
    lowest, highest = (4 * 1.0 + 4 * 100.0) / 8, (4 * 1.1 + 4 * 101.0) / 8
    stratified = stats.iqm_ci([low_stratum, high_stratum], n_resamples=FEW)
    assert lowest <= stratified.low < stratified.high <= highest
    pooled = stats.iqm_ci(np.concatenate([low_stratum, high_stratum]), n_resamples=FEW)
    assert pooled.low < lowest - 10 and pooled.high > highest + 10

    # probability of improvement: the entry wins everywhere in A and loses everywhere in B,
    # so any resample with equal counts per stratum gives exactly 1/2 (pairs: 2 n^2 of 4 n^2)
    entry = [[1.0] * 8, [10.0] * 8]
    smc = [[2.0] * 8, [5.0] * 8]
    improvement = stats.probability_of_improvement(entry, smc, n_resamples=FEW)
    assert improvement == (0.5, 0.5, 0.5)
    unstratified = stats.probability_of_improvement(np.concatenate(entry), np.concatenate(smc),
                                                    n_resamples=FEW)
    assert unstratified.high - unstratified.low > 0.2


def test_paired_resampling_keeps_episode_costs_together(rng):
    # an entry equal to the SMC on every seed: every paired resample has X = Y as multisets
    costs = lognormal_costs(rng, 12)
    paired = stats.probability_of_improvement(costs, costs.copy(), n_resamples=FEW)
    assert paired == (0.5, 0.5, 0.5)
    unpaired = stats.probability_of_improvement(costs, costs.copy(), paired=False,
                                                n_resamples=FEW)
    assert unpaired.value == 0.5 and unpaired.high - unpaired.low > 0.1


def test_matches_brute_force_stratified_bootstrap(rng):
    """Our arrangement of the data for scipy.stats.bootstrap against the stratified bootstrap
    written out in numpy with the same random stream. This mirrors scipy's resampling order
    (as of scipy 1.17: per sample, in order, ``rng.integers(0, n_k, (n_resamples, n_k))``);
    if a scipy upgrade changes that order, this test fails while the module may be fine."""
    n_resamples, seed = 300, 3
    entry = [lognormal_costs(rng, 5), lognormal_costs(rng, 7, scale=2.0)]
    smc = [lognormal_costs(rng, 5, scale=1.1), lognormal_costs(rng, 7, scale=1.5)]
    strata_scores = [s / e for e, s in zip(entry, smc)]

    def brute_force(statistic) -> np.ndarray:
        draw = np.random.default_rng(seed)
        picks = [draw.integers(0, len(e), (n_resamples, len(e))) for e in entry]
        return np.array([statistic([i[b] for i in picks]) for b in range(n_resamples)])

    def iqm_by_sorting(picks) -> float:
        pool = np.sort(np.concatenate([s[i] for s, i in zip(strata_scores, picks)]))
        cut = len(pool) // 4
        return pool[cut:len(pool) - cut].mean()

    def improvement_by_counting(picks) -> float:
        x = np.concatenate([e[i] for e, i in zip(entry, picks)])
        y = np.concatenate([s[i] for s, i in zip(smc, picks)])
        return np.mean((x[:, None] < y[None, :]) + 0.5 * (x[:, None] == y[None, :]))

    for ours, statistic in [
        (stats.iqm_ci(strata_scores, n_resamples=n_resamples, seed=seed), iqm_by_sorting),
        (stats.probability_of_improvement(entry, smc, n_resamples=n_resamples, seed=seed),
         improvement_by_counting),
    ]:
        expected = np.quantile(brute_force(statistic), [0.025, 0.975])
        np.testing.assert_allclose([ours.low, ours.high], expected, rtol=1e-12)


def test_percentile_interval_is_what_scipy_gives(rng):
    # one stratum: the interval is scipy's percentile bootstrap of trim_mean, nothing else
    sample = lognormal_costs(rng, 20)
    expected = scipy_stats.bootstrap(
        (sample,), lambda x, axis: scipy_stats.trim_mean(x, 0.25, axis=axis),
        n_resamples=FEW, method="percentile", rng=np.random.default_rng(5),
    ).confidence_interval
    ours = stats.iqm_ci(sample, n_resamples=FEW, seed=5)
    assert (ours.low, ours.high) == (expected.low, expected.high)


# --- bad input ------------------------------------------------------------------------------


def test_fewer_than_ten_episodes_rejected():
    message = raises_one_line("at least 10", stats.compare, [[1.0] * 4, [1.0] * 5],
                              [[2.0] * 4, [2.0] * 5])
    assert "9" in message


def test_mismatched_strata_rejected():
    raises_one_line("stratum 1 has 6 entry episodes but 5 SMC", stats.compare,
                    [[1.0] * 6, [1.0] * 6], [[2.0] * 6, [2.0] * 5])
    raises_one_line("same strata", stats.compare, [[1.0] * 6, [1.0] * 6], [[2.0] * 12])
    raises_one_line("same strata", stats.probability_of_improvement, [[1.0] * 6, [1.0] * 6],
                    [[2.0] * 12])
    raises_one_line("same seeds", stats.scores, [1.0, 2.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_non_positive_or_non_finite_costs_rejected(bad):
    entry = [[1.0] * 6, [1.0] * 6]
    entry[1][4] = bad
    smc = [[2.0] * 6, [2.0] * 6]
    message = raises_one_line("entry cost must be finite and > 0", stats.compare, entry, smc)
    assert "stratum 1 episode 4" in message
    raises_one_line("SMC cost must be finite and > 0", stats.compare, smc, entry)
    raises_one_line("finite and > 0", stats.scores, entry[1], smc[1])
    raises_one_line("finite and > 0", stats.probability_of_improvement, entry[1], smc[1])


def test_other_bad_input_rejected():
    raises_one_line("finite", stats.iqm, [1.0, np.nan])
    raises_one_line("non-empty", stats.iqm, [])
    raises_one_line("finite", stats.iqm_ci, [[1.0, 2.0], [np.inf, 1.0]])
    raises_one_line("at least 2 episodes", stats.iqm_ci, [[1.0, 2.0], [3.0]])
    raises_one_line("confidence", stats.iqm_ci, [1.0, 2.0], confidence=95)
    raises_one_line("n_resamples", stats.iqm_ci, [1.0, 2.0], n_resamples=0)
