"""Benchmark statistics: an entry's score against the SMC, its IQM with a stratified bootstrap
confidence interval, and the probability that it improves on the SMC.

Everything statistical is done by ``scipy.stats``; this module only arranges the data.

Definitions (costs are per episode, lower is better; the entry and the SMC run on the same
evaluation seeds, so episode ``i`` of a stratum is the same start state for both):

- **Score** of an episode: ``score_i = cost_SMC_i / cost_entry_i`` (:func:`scores`). Above 1 the
  entry did better than the SMC on that seed. Costs must be finite and > 0 (else ``ValueError``).
- **IQM** (:func:`iqm`): ``scipy.stats.trim_mean(x, 0.25)``, the mean of what is left after
  cutting ``floor(0.25 * n)`` values from each end of the sorted sample (for n = 8: the mean of
  the 3rd to 6th smallest).
- **Probability of improvement** (:func:`probability_of_improvement`), as in rliable:
  with X the entry's costs and Y the SMC's, pooled over the strata,
  ``P(X < Y) + 0.5 P(X = Y)`` over all ``n * m`` pairs ``(x, y)``. That is the Mann-Whitney U of
  the SMC's sample, ``scipy.stats.mannwhitneyu(Y, X).statistic / (n * m)`` (scipy's statistic
  counts the pairs where its *first* sample is larger, ties as 0.5). 1 means every entry
  episode beats every SMC episode, 0.5 that neither tends to cost less than the other.
- **Confidence intervals** (:func:`iqm_ci`, :func:`probability_of_improvement`): stratified
  percentile bootstrap, ``scipy.stats.bootstrap(..., method="percentile")`` with
  ``n_resamples=2000`` and ``rng=numpy.random.default_rng(seed)`` (``seed=0``) by default, so
  the same input and seed give the same interval bit for bit. Each stratum (e.g. one training
  seed of a learned entry) is passed to scipy as its own sample, so every resample draws
  ``n_k`` episodes with replacement *within* stratum ``k`` and then computes the statistic on
  the pooled resample; every stratum keeps its weight in every resample. For the probability of
  improvement the resampled unit is the episode, i.e. the pair (entry cost, SMC cost) on one
  seed (``paired=True``; scipy resamples episode indices, as its own ``paired`` option does); with
  ``paired=False`` the entry's and the SMC's costs are resampled independently within each
  stratum (rliable's independent bootstrap). The interval is the ``(1 - confidence) / 2`` and
  ``(1 + confidence) / 2`` quantiles (linear interpolation) of the 2000 resampled statistics.
  Since the strata are held fixed, the interval reflects the finite number of evaluation
  episodes of *these* training seeds, not the spread a fresh training seed would add.
- :func:`compare` puts it together for one (entry, scenario) and says whether the score's
  interval excludes 1 (``significant``).

Why the percentile method and not BCa (scipy's default): it is what rliable reports; on
degenerate data (e.g. all scores equal) it gives a zero-width interval where scipy's BCa gives
NaN with a ``DegenerateDataWarning``; its bounds are values the statistic actually took, so a
probability stays in [0, 1]; and BCa's jackknife adds one evaluation of the statistic per
episode. The price is somewhat worse coverage than BCa for small, skewed samples.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

#: The design's minimum number of episodes per (method, scenario).
MIN_EPISODES = 10
DEFAULT_CONFIDENCE = 0.95
DEFAULT_N_RESAMPLES = 2000
DEFAULT_SEED = 0
#: Fraction cut from each end of the sorted sample for the interquartile mean.
IQM_TRIM = 0.25
BOOTSTRAP_METHOD = "percentile"
# scipy >= 1.15 takes the Generator as `rng`; older releases (pyproject allows >= 1.10) take
# the same Generator as `random_state` and draw from it the same way.
_RNG_KEYWORD = "rng" if "rng" in inspect.signature(stats.bootstrap).parameters else "random_state"

#: One stratum (a 1-D array of per-episode values), a 2-D array (one row per stratum) or a
#: sequence of 1-D arrays (strata may differ in length).
Strata = ArrayLike | Sequence[ArrayLike]


class Estimate(NamedTuple):
    """A point estimate with the bounds of its bootstrap confidence interval."""

    value: float
    low: float
    high: float


def scores(entry_costs: ArrayLike, smc_costs: ArrayLike) -> np.ndarray:
    """Per-episode scores ``smc_costs / entry_costs`` on shared seeds (above 1: entry better)."""
    entry = _costs_1d(entry_costs, "entry cost")
    smc = _costs_1d(smc_costs, "SMC cost")
    if entry.shape != smc.shape:
        raise ValueError(f"entry and SMC costs must be on the same seeds, got {entry.size} "
                         f"entry and {smc.size} SMC episodes")
    return smc / entry


def iqm(values: ArrayLike) -> float:
    """Interquartile mean: ``scipy.stats.trim_mean(values, 0.25)``."""
    sample = _finite_1d(values, "IQM input")
    return float(stats.trim_mean(sample, IQM_TRIM))


def iqm_ci(
    strata: Strata,
    *,
    confidence: float = DEFAULT_CONFIDENCE,
    n_resamples: int = DEFAULT_N_RESAMPLES,
    seed: int = DEFAULT_SEED,
) -> Estimate:
    """IQM of the pooled values with a stratified percentile bootstrap interval.

    ``strata`` is one 1-D sample or several (see :data:`Strata`); each resample draws every
    stratum's values with replacement within that stratum, then takes the IQM of the pool.
    """
    samples = _as_strata(strata, "IQM input")
    for k, sample in enumerate(samples):
        if not np.all(np.isfinite(sample)):
            raise ValueError(f"IQM input must be finite, stratum {k} holds "
                             f"{float(sample[~np.isfinite(sample)][0])!r}")
    _check_resamplable(samples, "IQM input")

    def pooled_iqm(*resampled_strata: np.ndarray, axis: int = -1) -> np.ndarray:
        return stats.trim_mean(np.concatenate(resampled_strata, axis=axis), IQM_TRIM, axis=axis)

    value = float(stats.trim_mean(np.concatenate(samples), IQM_TRIM))
    low, high = _percentile_bootstrap(samples, pooled_iqm, confidence, n_resamples, seed)
    return Estimate(value, low, high)


def probability_of_improvement(
    entry_costs: Strata,
    smc_costs: Strata,
    *,
    paired: bool = True,
    confidence: float = DEFAULT_CONFIDENCE,
    n_resamples: int = DEFAULT_N_RESAMPLES,
    seed: int = DEFAULT_SEED,
) -> Estimate:
    """``P(entry cost < SMC cost) + 0.5 P(equal)`` over pooled episodes, with a stratified
    percentile bootstrap interval.

    ``entry_costs`` and ``smc_costs`` hold the same number of strata (a single 1-D sample each
    is one stratum). ``paired=True`` (same seeds; each stratum's two samples of equal length)
    resamples episodes, keeping an episode's two costs together; ``paired=False`` resamples the
    two samples of each stratum independently and allows different lengths.
    """
    entry = _cost_strata(entry_costs, "entry cost")
    smc = _cost_strata(smc_costs, "SMC cost")
    if len(entry) != len(smc):
        raise ValueError(f"entry and SMC costs must have the same strata, got {len(entry)} "
                         f"entry and {len(smc)} SMC strata")
    if paired:
        _check_paired(entry, smc)
    _check_resamplable(entry, "entry cost")
    _check_resamplable(smc, "SMC cost")

    value = float(_improvement_probability(np.concatenate(entry), np.concatenate(smc)))
    if paired:
        # scipy's own paired=True would draw the same indices for every stratum; resampling
        # one index array per stratum keeps the strata independent and the pairs together.
        def pooled_probability(*resampled_indices: np.ndarray, axis: int = -1) -> np.ndarray:
            picks = [np.moveaxis(i, axis, -1).astype(np.intp) for i in resampled_indices]
            pooled_entry = np.concatenate([e[i] for e, i in zip(entry, picks)], axis=-1)
            pooled_smc = np.concatenate([s[i] for s, i in zip(smc, picks)], axis=-1)
            return _improvement_probability(pooled_entry, pooled_smc)

        indices = [np.arange(len(e)) for e in entry]
        low, high = _percentile_bootstrap(indices, pooled_probability, confidence, n_resamples,
                                          seed)
    else:
        n_strata = len(entry)

        def pooled_probability(*resampled: np.ndarray, axis: int = -1) -> np.ndarray:
            pooled_entry = np.concatenate(resampled[:n_strata], axis=axis)
            pooled_smc = np.concatenate(resampled[n_strata:], axis=axis)
            return _improvement_probability(pooled_entry, pooled_smc, axis=axis)

        low, high = _percentile_bootstrap(entry + smc, pooled_probability, confidence,
                                          n_resamples, seed)
    return Estimate(value, low, high)


def compare(
    entry_costs_by_stratum: Strata,
    smc_costs_by_stratum: Strata,
    *,
    confidence: float = DEFAULT_CONFIDENCE,
    n_resamples: int = DEFAULT_N_RESAMPLES,
    seed: int = DEFAULT_SEED,
) -> dict[str, Any]:
    """Summary of one entry against the SMC on shared seeds, as a JSON-able dict.

    Stratum ``k`` of the SMC's costs holds the SMC's costs on the seeds of the entry's stratum
    ``k`` (same length). Keys: ``n_strata``, ``n_episodes``, ``score_iqm``, ``score_ci``
    ``[low, high]`` (:func:`iqm_ci` of the per-episode :func:`scores`), ``p_improve``,
    ``p_improve_ci`` ``[low, high]`` (:func:`probability_of_improvement`, paired), ``wins``
    (episodes with entry cost < SMC cost), ``significant`` (the score interval excludes 1),
    and the settings ``confidence``, ``n_resamples``, ``seed``.
    """
    entry = _cost_strata(entry_costs_by_stratum, "entry cost")
    smc = _cost_strata(smc_costs_by_stratum, "SMC cost")
    if len(entry) != len(smc):
        raise ValueError(f"entry and SMC costs must have the same strata, got {len(entry)} "
                         f"entry and {len(smc)} SMC strata")
    _check_paired(entry, smc)
    n_episodes = sum(len(e) for e in entry)
    if n_episodes < MIN_EPISODES:
        raise ValueError(f"at least {MIN_EPISODES} episodes are needed, got {n_episodes}")

    settings = {"confidence": confidence, "n_resamples": n_resamples, "seed": seed}
    score = iqm_ci([scores(e, s) for e, s in zip(entry, smc)], **settings)
    improvement = probability_of_improvement(entry, smc, paired=True, **settings)
    return {
        "n_strata": len(entry),
        "n_episodes": n_episodes,
        "score_iqm": score.value,
        "score_ci": [score.low, score.high],
        "p_improve": improvement.value,
        "p_improve_ci": [improvement.low, improvement.high],
        "wins": int(sum(np.count_nonzero(e < s) for e, s in zip(entry, smc))),
        "significant": bool(score.low > 1.0 or score.high < 1.0),
        "confidence": float(confidence),
        "n_resamples": int(n_resamples),
        "seed": int(seed),
    }


def _improvement_probability(entry: np.ndarray, smc: np.ndarray, axis: int = -1) -> np.ndarray:
    # U of the SMC's sample counts pairs where the SMC's cost is larger, i.e. the entry wins.
    # Only the statistic is used; "asymptotic" just avoids scipy's exact p-value computation.
    u_smc = stats.mannwhitneyu(smc, entry, axis=axis, method="asymptotic").statistic
    return u_smc / (entry.shape[axis] * smc.shape[axis])


def _percentile_bootstrap(
    samples: list[np.ndarray],
    statistic: Any,
    confidence: float,
    n_resamples: int,
    seed: int,
) -> tuple[float, float]:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if isinstance(n_resamples, bool) or not isinstance(n_resamples, int | np.integer) \
            or n_resamples < 1:
        raise ValueError(f"n_resamples must be an int >= 1, got {n_resamples!r}")
    result = stats.bootstrap(
        samples,
        statistic,
        n_resamples=int(n_resamples),
        vectorized=True,
        axis=-1,
        confidence_level=confidence,
        method=BOOTSTRAP_METHOD,
        **{_RNG_KEYWORD: np.random.default_rng(seed)},
    )
    interval = result.confidence_interval
    return float(interval.low), float(interval.high)


def _as_strata(data: Strata, what: str) -> list[np.ndarray]:
    """One float array per stratum: a 1-D input is one stratum, a 2-D one has a row each."""
    if isinstance(data, np.ndarray) or not isinstance(data, Sequence) or not data \
            or all(np.ndim(item) == 0 for item in data):
        array = np.asarray(data, dtype=float)
        if array.ndim == 1:
            data = [array]
        elif array.ndim == 2:
            data = list(array)
        else:
            raise ValueError(f"{what} must be a 1-D sample or a list of 1-D strata, "
                             f"got shape {array.shape}")
    strata = [np.asarray(stratum, dtype=float) for stratum in data]
    if not strata:
        raise ValueError(f"{what} must hold at least one stratum, got none")
    for k, stratum in enumerate(strata):
        if stratum.ndim != 1 or stratum.size == 0:
            raise ValueError(f"{what} stratum {k} must be a non-empty 1-D sample, "
                             f"got shape {stratum.shape}")
    return strata


def _cost_strata(data: Strata, what: str) -> list[np.ndarray]:
    strata = _as_strata(data, what)
    for k, stratum in enumerate(strata):
        bad = ~(np.isfinite(stratum) & (stratum > 0))
        if bad.any():
            episode = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{what} must be finite and > 0, stratum {k} episode {episode} "
                             f"is {float(stratum[episode])!r}")
    return strata


def _costs_1d(data: ArrayLike, what: str) -> np.ndarray:
    array = np.asarray(data, dtype=float)
    if array.ndim != 1:
        raise ValueError(f"{what}s must be a 1-D sample, got shape {array.shape}")
    return _cost_strata(array, what)[0]


def _finite_1d(data: ArrayLike, what: str) -> np.ndarray:
    array = np.asarray(data, dtype=float)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{what} must be a non-empty 1-D sample, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be finite, got {float(array[~np.isfinite(array)][0])!r}")
    return array


def _check_paired(entry: list[np.ndarray], smc: list[np.ndarray]) -> None:
    for k, (e, s) in enumerate(zip(entry, smc)):
        if len(e) != len(s):
            raise ValueError(f"stratum {k} has {len(e)} entry episodes but {len(s)} SMC "
                             f"episodes; paired strata must be on the same seeds")


def _check_resamplable(strata: list[np.ndarray], what: str) -> None:
    # scipy.stats.bootstrap needs 2 values per sample; a 1-value stratum would also be a
    # constant in every resample and make the interval look narrower than the data allow.
    for k, stratum in enumerate(strata):
        if len(stratum) < 2:
            raise ValueError(f"every {what} stratum needs at least 2 episodes to resample, "
                             f"stratum {k} has {len(stratum)}")
