"""Benchmark statistics: one entry against the reference controller (the SMC) on shared
evaluation seeds, and the verdicts of a table of such comparisons.

Data. Costs are per episode, lower is better, finite and >= 0 (else ``ValueError``, one line);
a cost below ``COST_FLOOR`` (1e-6, a millionth of each task's cost unit, below what any of its
sensors resolves) is raised to it, so an episode with nothing to do (a cost of exactly 0) is
compared, and two of them tie.
An entry has ``K`` strata, one per training seed (a baseline has one); stratum ``k`` holds
``n_k`` episodes, and episode ``i`` of stratum ``k`` ran on the same evaluation seed (the same
start state, parameters and disturbances) for the entry and the reference: ``e_ki`` is the
entry's cost, ``s_ki`` the reference's. Optional failure flags (the metric ``failed``, 1.0 for a
failed episode) come in the same shape.

Definitions (all in :func:`compare`):

- **log-ratio** of an episode: ``d_ki = log(s_ki) - log(e_ki)`` (:func:`log_ratios`); above 0
  the entry cost less than the SMC on that seed. A cost ratio and its inverse are equally far
  from 0, so better and worse weigh the same.
- **Score**: the geometric mean of ``s / e``, ``score = exp(mean_k mean_i d_ki)``: the mean
  over strata of each stratum's mean log-ratio, so each training seed weighs the same (with
  equal ``n_k`` this is the plain mean over all episodes). Above 1: better than the SMC.
- **Probability of improvement** ``p_improve``: the share of shared seeds won, with
  ``w_ki = 1`` if ``e_ki < s_ki``, ``0.5`` if ``e_ki == s_ki``, ``0`` otherwise, averaged as
  the log-ratio (``mean_k mean_i w_ki``). It is paired: it compares the two controllers on the
  same seed, never an episode of one with another seed's episode of the other. ``wins`` counts
  the episodes with ``e < s``, ``ties`` those with ``e == s``.
- **Tail figures**: ``mean_ratio = mean_k mean_i s_ki / mean_k mean_i e_ki`` (the ratio of
  mean costs; a few catastrophic episodes dominate it) and the **worst-decile cost** of each
  side, its CVaR at 10 %: the mean of the ``ceil(N / 10)`` largest of its ``N`` pooled paired
  costs (``cost_worst_decile`` and ``cost_worst_decile_reference``, :func:`cvar`). Their ratio
  is the **tail ratio** ``tail_ratio`` (the reference's over the entry's; above 1: a lighter
  tail) with its bootstrap interval ``tail_ratio_ci`` (the same resampling as the score's,
  :func:`tail_bootstrap`). ``wrecks`` counts the episodes costing more than ``WRECK_FACTOR``
  (10) times the reference's on the same seed.
- **Failures** (when flags are given): ``failures`` and ``failures_reference`` count the failed
  episodes of each side over the paired episodes (a reference shared by ``K`` strata is counted
  ``K`` times); ``failures_entry_only`` counts the episodes where the entry failed and the
  reference did not, or failed earlier (a failure's cost falls with its step,
  ``smc_gym.metrics.failure_cost``, so of two failures on one seed the costlier came first);
  ``failures_reference_only`` the reverse.
- **One distinct episode** (``deterministic``): when the reference's costs span less than
  ``DETERMINISTIC_WIDTH`` (the minimum effect, 1 %) of their largest value, the suite sampled
  nothing a verdict could resolve (seeds that differ by float noise are one episode, whatever
  their number or the entry's own costs), so there is one distinct episode per stratum:
  ``distinct_episodes = K`` (else the number of paired episodes), the counts above (``wins``,
  ``ties``, failures) are taken over those ``K`` episodes, and there is no interval, no p-value
  and no test (verdict ``"n = 1"``). Repeating one episode 100 times is not 100 samples.
- **Intervals** (``score_ci``, ``p_improve_ci``; ``confidence = 0.95``) are percentile
  bootstrap intervals: the ``(1 - confidence) / 2`` and ``(1 + confidence) / 2`` quantiles of
  ``B = n_resamples`` (9999) resampled statistics, each resample pairing the entry and the SMC
  on the same seeds (an episode's ``d`` and ``w`` are drawn together).

  * ``K = 1`` (a baseline, or a single training seed): ``scipy.stats.bootstrap`` of the mean of
    ``d`` and of the mean of ``w``, ``method="percentile"``, episodes resampled with
    replacement; both calls get ``numpy.random.default_rng(seed)`` and so draw the same episode
    indices. The interval covers the evaluation noise only (``interval_covers``): nothing about
    what another training seed would give.
  * ``K >= 2``: a **two-level bootstrap** (:func:`two_level_bootstrap`, hand-written since
    scipy resamples one level only): each resample draws ``K`` training seeds with replacement,
    then episodes with replacement, and takes the mean over the drawn seeds of their resampled
    mean. The design is **crossed** (every training seed ran on the same evaluation seeds, as
    the reference did): one draw of evaluation seeds per resample is shared by all drawn
    training seeds and by the reference (strata of one size are taken to be crossed; of other
    sizes, each drawn seed draws its own ``n_k`` episodes, nested). Copies of one training seed
    then give that seed's interval, not one narrower by the root of their number. A spread
    between training seeds widens the interval (three seeds at ratios 0.9, 1.0 and 1.1 give
    about [0.9, 1.1], not a zero-width interval). The random stream is
    ``numpy.random.default_rng(seed)``: first ``integers(0, K, (B, K))`` for the seeds, then
    ``random((B, 1, n))`` for the shared evaluation seeds (crossed) or ``random((B, K, max
    n_k))`` (nested; episode ``floor(u * n_k)`` of the drawn seed, draws past ``n_k`` unused).

  The score's interval is ``exp`` of the interval of the mean log-ratio. The same input and
  seed give the same numbers, bit for bit.
- **p-value** (``p_value``, two-sided, against the minimum effect: H0 ``|mean log-ratio| <=
  log(1 + MIN_EFFECT)``, a score within 1.01 and 1/1.01), from the same bootstrap distribution
  ``T*`` of the mean log-ratio, by inverting the percentile interval (:func:`margin_p_value`):
  ``p = min(1, 2 min(1 + #{T* <= m}, 1 + #{T* >= -m}) / (B + 1))`` with ``m = log 1.01``; the
  score's interval at level ``1 - alpha`` lies beyond the margin about when ``p < alpha``, so
  an interval that straddles it is not a claim (a point estimate past the margin, carried by
  one outlier seed, is not enough). The smallest attainable value is
  ``2 / (B + 1)`` (``p_floor``, 2e-4 for B = 9999), which keeps a family of fewer than 250
  comparisons testable at 5 % after Holm; a benchmark report with a larger family is scored
  with the B it needs (:func:`resamples_for`). Chosen over ``scipy.stats.wilcoxon`` because it tests
  the score's own quantity (the mean log-ratio, not a median) and extends to two levels.
- **Seed level** (``K >= 2``, :func:`seed_level`): the per-seed scores ``seed_scores``, their
  t-interval ``seed_ci`` and the t-test of the same H0 over the ``K`` per-seed mean
  log-ratios, ``seed_p`` (``None`` for one seed; 1 when the seeds do not differ at all, copies
  of one run). The bootstrap of five seeds is over-confident (its interval is about 0.6 of the
  t-interval's width, and its p-value reaches 2e-4 where no exact test on five seeds goes below
  0.0625); a claim from several training seeds needs both.
- **Family of a report** (:func:`holm`, :func:`apply_holm`, :func:`apply_holm_report`): every
  tested verdict a report prints (its tables, sweeps and head-to-head tables), the
  reference's own rows and the ``n = 1`` cells excluded, is one family of ``m = comparisons``
  tests; Holm's step-down adjustment,
  ``p_holm_(j) = max_{i <= j} min(1, (m - i + 1) p_(i))`` over the sorted p-values, holds the
  family-wise error at ``alpha = 0.05``. :func:`compare` alone is a family of one. ``m``
  counts distinct tests: rows that repeat one test (the same costs on the same seeds against
  the same reference costs, with the same settings, ``test_key``: two budgets whose searches
  chose one config, scored against a rival whose searches also did) are one hypothesis, since
  one is falsely rejected exactly when the other is; counting each copy would make every
  other test of the report pay for the repetition.
- **Verdict** (:func:`decide`), in this order: ``"reference"`` for the reference's own row
  (score 1, no test); ``"worse"`` if the entry fails on any seed where the reference does not
  (``failures_entry_only > 0``): a failure outweighs any gain elsewhere, so such an entry
  never reads as equal or better; ``"n = 1"`` for one distinct episode (not tested);
  ``"no difference"`` if ``p_holm >= alpha`` (none of at least 1 % shown, which is not a
  proof of equality), or if several training seeds' ``seed_p >= alpha``; ``"worse"`` if the
  score is below 1; ``"better"`` if the tail is shown not worse by more than ``TAIL_MARGIN``
  (the lower bound of ``tail_ratio_ci`` at least ``1 / (1 + TAIL_MARGIN)`` = 0.8); else
  ``"better typical, worse tail"`` (tail ratio below 1) or ``"better typical, tail not shown"``.
- **Training seeds** (``n_strata``): a claim about a learning method (not about these trained
  agents) needs ``MIN_TRAINING_SEEDS = 5`` or more; ``method_claim`` says whether a cell has
  them.

Why percentile and not BCa (scipy's default): on degenerate data (every log-ratio equal) it
gives a zero-width interval where BCa gives NaN; its bounds are values the statistic took, so
a share stays in [0, 1]; it inverts into the p-value above; BCa's jackknife has no two-level
analogue. The price is somewhat worse coverage than BCa for small, skewed samples.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

# the ranking statistic and the floor under a cost of 0 are shared with model selection
from smc_gym.agents.core.selection import COST_FLOOR, mean_log_cost  # noqa: F401

#: The design's minimum number of episodes per (method, scenario).
MIN_EPISODES = 10
#: Training seeds a claim about a learning method needs.
MIN_TRAINING_SEEDS = 5
#: Minimum effect on the geometric-mean ratio before "better" (>= 1.01) or "worse" (<= 1/1.01).
MIN_EFFECT = 0.01
#: Family-wise error rate of a table (Holm).
ALPHA = 0.05
DEFAULT_CONFIDENCE = 0.95
DEFAULT_N_RESAMPLES = 9999


def resamples_for(m: int, alpha: float = ALPHA) -> int:
    """The number of bootstrap resamples B a Holm family of ``m`` tests needs: the smallest
    ``10000 j - 1`` (at least :data:`DEFAULT_N_RESAMPLES`) with ``m p_floor <= alpha / 2``,
    ``p_floor = 2 / (B + 1)``, so a cell at the bootstrap's floor still passes Holm's first
    step with a margin of 2 (258 tests: B = 29 999)."""
    need = 4.0 * max(int(m), 0) / alpha
    return max(DEFAULT_N_RESAMPLES, int(math.ceil(need / 10000.0)) * 10000 - 1)
DEFAULT_SEED = 0
BOOTSTRAP_METHOD = "percentile"
#: Share of the worst episodes in the worst-decile cost and in the tail (CVaR) of each side.
WORST_FRACTION = 0.1
#: A ``better`` needs the tail shown not worse by more than this: the lower bound of the tail
#: ratio's interval at least ``1 / (1 + TAIL_MARGIN)``.
TAIL_MARGIN = 0.25
#: An episode costing more than this many times the reference's on the same seed is a wreck.
WRECK_FACTOR = 10.0
#: A suite is one episode when the reference's costs span less than this share of their
#: largest value: seeds that differ by less than the minimum effect sample nothing a verdict
#: could resolve, and float noise cannot make such a suite testable.
DETERMINISTIC_WIDTH = MIN_EFFECT
BETTER_WORSE_TAIL = "better typical, worse tail"
BETTER_UNSURE_TAIL = "better typical, tail not shown"
#: a learned entry whose checkpoint was chosen on (noise-only copies of) the test episode
SELECTED_ON_TEST = "selected on the test episode"
VERDICTS = ("better", BETTER_WORSE_TAIL, BETTER_UNSURE_TAIL, "worse", "no difference", "n = 1",
            SELECTED_ON_TEST, "reference")
EVALUATION_NOISE_ONLY = "evaluation noise only"
# scipy >= 1.15 takes the Generator as `rng`; older releases (pyproject allows >= 1.10) take
# the same Generator as `random_state` and draw from it the same way.
_RNG_KEYWORD = "rng" if "rng" in inspect.signature(stats.bootstrap).parameters else "random_state"
#: resampled values held in memory at once by the two-level bootstrap
_CHUNK_VALUES = 2_000_000

#: One stratum (a 1-D array of per-episode values), a 2-D array (one row per stratum) or a
#: sequence of 1-D arrays (strata may differ in length).
Strata = ArrayLike | Sequence[ArrayLike]


class Estimate(NamedTuple):
    """A point estimate with the bounds of its bootstrap confidence interval."""

    value: float
    low: float
    high: float


class PairedBootstrap(NamedTuple):
    """The paired bootstrap of one comparison (see the module docstring)."""

    log_ratio: Estimate  #: mean log-ratio and its interval
    p_improve: Estimate  #: share of seeds won and its interval
    p_value: float  #: two-sided, from the bootstrap distribution of the mean log-ratio
    method: str


@dataclass
class Comparison:
    """One entry against the reference on shared seeds (:func:`compare`; every figure is
    defined in the module docstring). :func:`apply_holm` sets ``p_holm``, ``comparisons``,
    ``alpha`` and the verdict of a family's comparisons; :meth:`as_dict` is the JSON record
    (``results.json``'s ``score``)."""

    #: strata (training seeds) and episodes behind the comparison
    n_strata: int
    n_episodes: int
    episodes_per_stratum: list[int]
    #: one distinct episode per stratum (the reference's costs span < DETERMINISTIC_WIDTH)
    deterministic: bool
    distinct_episodes: int
    #: the score: geometric mean of cost_ref / cost_entry, its log and its interval
    score_geomean: float
    log_ratio_mean: float
    #: share of seeds won (ties half) and its interval; episodes won, tied, wrecked
    p_improve: float
    wins: int
    ties: int
    wrecks: int
    #: tail figures: ratio of mean costs, each side's CVaR at 10 % and their ratio
    mean_ratio: float
    cost_worst_decile: float
    cost_worst_decile_reference: float
    tail_ratio: float
    #: the smallest p-value the bootstrap can give
    p_floor: float
    #: enough training seeds for a claim about a learning method
    method_claim: bool
    reference: bool
    selected_on_test: bool
    #: settings
    confidence: float
    n_resamples: int
    seed: int
    alpha: float
    min_effect: float
    tail_margin: float = TAIL_MARGIN
    min_training_seeds: int = MIN_TRAINING_SEEDS
    score_ci: list[float] | None = None
    p_improve_ci: list[float] | None = None
    tail_ratio_ci: list[float] | None = None
    #: failed episodes of each side, and where only one side failed (or failed earlier)
    failures: int | None = None
    failures_reference: int | None = None
    failures_entry_only: int | None = None
    failures_reference_only: int | None = None
    #: the test: its p-value against the margin, Holm-adjusted over ``comparisons``
    p_value: float | None = None
    p_holm: float | None = None
    comparisons: int = 0
    #: the training seeds as the sample: per-seed scores, their t-interval and t-test
    seed_scores: list[float] | None = None
    seed_ci: list[float] | None = None
    seed_p: float | None = None
    verdict: str = ""
    verdict_reason: str = ""
    interval_covers: str | None = None
    method: str | None = None
    #: a digest of the paired costs, failure flags and test settings: rows with one key
    #: repeat one test and count once in a Holm family (None: always a test of its own)
    test_key: str | None = None

    @property
    def tested(self) -> bool:
        """Part of a Holm family: not the reference's own row, and a p-value to adjust."""
        return not self.reference and self.p_value is not None

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> Comparison:
        """The comparison a JSON record (:meth:`as_dict`, ``results.json``) holds."""
        return cls(**{f.name: record[f.name] for f in dataclasses.fields(cls) if f.name in record})

    @classmethod
    def of(cls, score: Comparison | Mapping[str, Any] | None) -> Comparison | None:
        """``score`` as a :class:`Comparison`: as it is, read from its JSON record, or
        ``None`` (a cell that could not be compared)."""
        return score if score is None or isinstance(score, cls) else cls.from_dict(score)


def log_ratios(entry_costs: ArrayLike, smc_costs: ArrayLike) -> np.ndarray:
    """Per-episode ``log(smc_cost) - log(entry_cost)`` on shared seeds (above 0: entry
    better)."""
    entry, smc = _pair_1d(entry_costs, smc_costs)
    return np.log(smc) - np.log(entry)


def scores(entry_costs: ArrayLike, smc_costs: ArrayLike) -> np.ndarray:
    """Per-episode ratios ``smc_cost / entry_cost`` on shared seeds (above 1: entry better)."""
    entry, smc = _pair_1d(entry_costs, smc_costs)
    return smc / entry


def win_shares(entry_costs: ArrayLike, smc_costs: ArrayLike) -> np.ndarray:
    """Per-episode ``1`` (entry cost lower), ``0.5`` (equal) or ``0`` (higher)."""
    entry, smc = _pair_1d(entry_costs, smc_costs)
    return (entry < smc) + 0.5 * (entry == smc)


def holm(p_values: ArrayLike) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given.

    With the ``m`` p-values sorted, ``p_(1) <= ... <= p_(m)``, the adjusted value of the
    ``j``-th smallest is ``max_{i <= j} min(1, (m - i + 1) p_(i))``; rejecting where the
    adjusted value is below ``alpha`` holds the family-wise error at ``alpha``.
    """
    p = np.asarray(p_values, dtype=float)
    if p.ndim != 1:
        raise ValueError(f"p-values must be a 1-D sequence, got shape {p.shape}")
    if not np.all((p >= 0.0) & (p <= 1.0)):
        bad = p[~((p >= 0.0) & (p <= 1.0))][0]
        raise ValueError(f"p-values must be in [0, 1], got {float(bad)!r}")
    m = p.size
    adjusted = np.empty(m)
    running = 0.0
    for rank, i in enumerate(np.argsort(p, kind="stable")):
        running = max(running, min(1.0, (m - rank) * float(p[i])))
        adjusted[i] = running
    return adjusted.tolist()


def bootstrap_p_value(distribution: ArrayLike, null: float = 0.0) -> float:
    """Two-sided p-value of ``statistic == null`` by inverting the percentile interval:
    ``min(1, 2 min(1 + #{T* <= null}, 1 + #{T* >= null}) / (B + 1))`` (:func:`margin_p_value`
    of ``T* - null`` with no margin; a float difference keeps the sign of the comparison)."""
    return margin_p_value(np.asarray(distribution, dtype=float) - null, 0.0)


def _resampled_indices(sizes: np.ndarray, n_resamples: int, seed: int, crossed: bool):
    """The resamples of a two-level bootstrap in chunks: ``(ks, episodes, used)``, the drawn
    strata ``(b, K)``, the drawn episode of each slot ``(b, K, n_max)`` and which slots count.

    Nested (``crossed=False``): each drawn stratum draws its own episodes. Crossed: every
    stratum ran on the same evaluation seeds (equal sizes), so one draw of episodes per
    resample is shared by all drawn strata (and by the reference, paired to them): the
    evaluation seeds are resampled once, the training seeds on top."""
    n_strata, n_max = len(sizes), int(sizes.max())
    if crossed and not np.all(sizes == n_max):
        raise ValueError(f"a crossed bootstrap needs strata of one size (the same evaluation "
                         f"seeds), got sizes {sizes.tolist()}")
    rng = np.random.default_rng(seed)
    drawn_strata = rng.integers(0, n_strata, (n_resamples, n_strata))
    chunk = max(1, _CHUNK_VALUES // (n_strata * n_max))
    slots = np.arange(n_max)
    for start in range(0, n_resamples, chunk):
        ks = drawn_strata[start:start + chunk]  # (b, K)
        n = sizes[ks][..., None]  # (b, K, 1)
        u = rng.random((len(ks), 1 if crossed else n_strata, n_max))
        episodes = np.broadcast_to(np.minimum((u * n).astype(np.intp), n - 1),
                                   (len(ks), n_strata, n_max))
        yield ks, episodes, slots < n


def two_level_bootstrap(
    values_by_stratum: Sequence[ArrayLike],
    *,
    n_resamples: int = DEFAULT_N_RESAMPLES,
    seed: int = DEFAULT_SEED,
    crossed: bool = False,
) -> np.ndarray:
    """Bootstrap distribution of ``mean_k mean_i x_ki`` resampling strata, then episodes.

    ``values_by_stratum[k]`` has shape ``(q, n_k)``: ``q`` per-episode quantities of stratum
    ``k`` resampled together (the same episodes for each). Returns shape ``(q, n_resamples)``.
    Each resample draws ``K`` strata with replacement, then ``n_k`` episodes with replacement
    within each drawn stratum ``k`` (``crossed``: one draw of episodes shared by every drawn
    stratum, :func:`_resampled_indices`); the random stream is the module docstring's.
    """
    _check_n_resamples(n_resamples)
    blocks = [np.atleast_2d(np.asarray(v, dtype=float)) for v in values_by_stratum]
    if not blocks or any(b.ndim != 2 or b.shape[1] == 0 for b in blocks) \
            or len({b.shape[0] for b in blocks}) != 1:
        raise ValueError("two_level_bootstrap needs strata of shape (q, n_k), n_k >= 1, "
                         "with the same q")
    n_strata, q = len(blocks), blocks[0].shape[0]
    sizes = np.array([b.shape[1] for b in blocks])
    padded = np.zeros((q, n_strata, int(sizes.max())))
    for k, b in enumerate(blocks):
        padded[:, k, :b.shape[1]] = b
    out = np.empty((q, n_resamples))
    start = 0
    for ks, episodes, used in _resampled_indices(sizes, n_resamples, seed, crossed):
        n = sizes[ks]
        for j in range(q):
            picked = padded[j][ks[..., None], episodes]  # (b, K, n_max)
            means = np.where(used, picked, 0.0).sum(axis=-1) / n
            out[j, start:start + len(ks)] = means.mean(axis=-1)
        start += len(ks)
    return out


def cvar(costs: ArrayLike, fraction: float = WORST_FRACTION) -> float:
    """The mean of the ``ceil(fraction N)`` largest of ``N`` costs (the conditional value at
    risk of the worst ``fraction``)."""
    c = np.sort(np.asarray(costs, dtype=float).ravel())
    return float(c[-max(1, math.ceil(fraction * c.size)):].mean())


def tail_bootstrap(entry: Sequence[np.ndarray], smc: Sequence[np.ndarray], *,
                   n_resamples: int = DEFAULT_N_RESAMPLES, seed: int = DEFAULT_SEED,
                   crossed: bool = False) -> np.ndarray:
    """Bootstrap distribution of the log tail ratio ``log(cvar(smc) / cvar(entry))``, each side's
    CVaR over its pooled resampled episodes (the worst ``ceil(WORST_FRACTION N)`` of the ``N``
    episodes of the data), the two sides resampled together on the same seeds as
    :func:`two_level_bootstrap` resamples (its own stream, ``seed + 1``)."""
    sizes = np.array([len(e) for e in entry])
    m = max(1, math.ceil(WORST_FRACTION * int(sizes.sum())))
    sides = []
    for data in (entry, smc):
        padded = np.zeros((len(sizes), int(sizes.max())))
        for k, x in enumerate(data):
            padded[k, :len(x)] = x
        sides.append(padded)
    out = np.empty(n_resamples)
    start = 0
    for ks, episodes, used in _resampled_indices(sizes, n_resamples, seed + 1, crossed):
        tails = []
        for padded in sides:
            picked = np.where(used, padded[ks[..., None], episodes], -np.inf)
            flat = picked.reshape(len(ks), -1)
            tails.append(np.partition(flat, -m, axis=1)[:, -m:].mean(axis=1))
        out[start:start + len(ks)] = np.log(tails[1]) - np.log(tails[0])
        start += len(ks)
    return out


def margin_p_value(distribution: ArrayLike, margin: float) -> float:
    """Two-sided p-value of ``|statistic| <= margin`` against ``|statistic| > margin``: twice
    the smaller of the one-sided bootstrap p-values ``(1 + #{T* <= margin}) / (B + 1)`` (for an
    effect above ``+margin``) and ``(1 + #{T* >= -margin}) / (B + 1)`` (below ``-margin``);
    ``margin = 0`` is :func:`bootstrap_p_value`."""
    t = np.asarray(distribution, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("a bootstrap distribution must be a non-empty finite 1-D sample")
    above = 1 + int(np.count_nonzero(t <= margin))
    below = 1 + int(np.count_nonzero(t >= -margin))
    return min(1.0, 2.0 * min(above, below) / (t.size + 1))


def seed_level(log_ratios_by_stratum: Sequence[np.ndarray], *, confidence: float,
               margin: float) -> dict[str, Any]:
    """The training seeds as the sample (``K >= 2``): the per-seed mean log-ratios ``m_k``,
    their t-interval (``scipy.stats.t``, ``K - 1`` degrees of freedom) as a score interval, and
    the two-sided t-test of ``|mean m| <= margin`` (as :func:`margin_p_value`). Seeds with no
    spread at all (copies of one run) give no test (``p = 1``)."""
    m = np.array([float(np.mean(x)) for x in log_ratios_by_stratum])
    k = m.size
    mean, sd = float(m.mean()), float(m.std(ddof=1))
    se = sd / math.sqrt(k)
    out = {"seed_scores": np.exp(m).tolist(), "seed_ci": None, "seed_p": 1.0}
    if se > 0:
        half = float(stats.t.ppf((1.0 + confidence) / 2.0, k - 1)) * se
        above = float(stats.t.sf((mean - margin) / se, k - 1))
        below = float(stats.t.cdf((mean + margin) / se, k - 1))
        out.update(seed_ci=[math.exp(mean - half), math.exp(mean + half)],
                   seed_p=min(1.0, 2.0 * min(above, below)))
    return out


def paired_bootstrap(
    entry_costs_by_stratum: Strata,
    smc_costs_by_stratum: Strata,
    *,
    confidence: float = DEFAULT_CONFIDENCE,
    n_resamples: int = DEFAULT_N_RESAMPLES,
    seed: int = DEFAULT_SEED,
    crossed: bool | None = None,
    margin: float = 0.0,
) -> PairedBootstrap:
    """Mean log-ratio and share of seeds won with their paired intervals and the p-value of
    ``|mean log-ratio| <= margin`` (:func:`margin_p_value`): scipy's bootstrap for one stratum,
    :func:`two_level_bootstrap` for several, crossed (``None``: when the strata have one size,
    the benchmark's design of every training seed on the same evaluation seeds)."""
    _check_confidence(confidence)
    _check_n_resamples(n_resamples)
    entry, smc = _paired_strata(entry_costs_by_stratum, smc_costs_by_stratum)
    for k, e in enumerate(entry):
        if len(e) < 2:
            raise ValueError(f"every stratum needs at least 2 episodes to resample, stratum {k} "
                             f"has {len(e)}")
    if crossed is None:
        crossed = _one_size(entry)
    d = [np.log(s) - np.log(e) for e, s in zip(entry, smc, strict=True)]
    w = [(e < s) + 0.5 * (e == s) for e, s in zip(entry, smc, strict=True)]
    value_d = float(np.mean([x.mean() for x in d]))
    value_w = float(np.mean([x.mean() for x in w]))
    quantiles = [(1.0 - confidence) / 2.0, (1.0 + confidence) / 2.0]
    if len(entry) == 1:
        method = "paired percentile bootstrap over episodes (scipy.stats.bootstrap)"
        results = [stats.bootstrap((x[0],), _mean, n_resamples=int(n_resamples),
                                   vectorized=True, axis=-1, confidence_level=confidence,
                                   method=BOOTSTRAP_METHOD,
                                   **{_RNG_KEYWORD: np.random.default_rng(seed)})
                   for x in (d, w)]
        bounds = [(float(r.confidence_interval.low), float(r.confidence_interval.high))
                  for r in results]
        distribution_d = np.asarray(results[0].bootstrap_distribution, dtype=float)
    else:
        method = ("crossed two-level paired percentile bootstrap (training seeds, then the "
                  "evaluation seeds shared by all of them)" if crossed else
                  "two-level paired percentile bootstrap (training seeds, then episodes)")
        dist = two_level_bootstrap([np.vstack([x, y]) for x, y in zip(d, w, strict=True)],
                                   n_resamples=n_resamples, seed=seed, crossed=crossed)
        bounds = [tuple(float(v) for v in np.quantile(row, quantiles)) for row in dist]
        distribution_d = dist[0]
    (d_low, d_high), (w_low, w_high) = bounds
    return PairedBootstrap(Estimate(value_d, d_low, d_high), Estimate(value_w, w_low, w_high),
                           margin_p_value(distribution_d, margin), method)


def is_deterministic(entry_costs_by_stratum: Strata, smc_costs_by_stratum: Strata) -> bool:
    """True when the reference's costs span less than ``DETERMINISTIC_WIDTH`` of their largest
    value: the suite's seeds sample nothing a verdict could resolve, one distinct episode per
    stratum (the same rule for every entry, whatever its own costs do)."""
    _, smc = _paired_strata(entry_costs_by_stratum, smc_costs_by_stratum)
    reference = np.concatenate(smc)
    return bool(reference.max() - reference.min() < DETERMINISTIC_WIDTH * reference.max())


def test_key(entry: Sequence[np.ndarray], smc: Sequence[np.ndarray],
             flags: tuple[Sequence[np.ndarray], Sequence[np.ndarray]] | None, *,
             confidence: float, n_resamples: int, seed: int, min_effect: float) -> str:
    """A digest of one test's data and settings (the paired cost strata, the failure flags
    and what the bootstrap is run with): two comparisons with one key are one test, bit for
    bit, and give the same p-value."""
    import hashlib

    h = hashlib.sha256(repr((float(confidence), int(n_resamples), int(seed),
                             float(min_effect), flags is None)).encode())
    for group in (entry, smc, *(flags or ())):
        h.update(b"|")
        for x in group:
            a = np.ascontiguousarray(x)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
    return h.hexdigest()[:16]


def compare(
    entry_costs_by_stratum: Strata,
    smc_costs_by_stratum: Strata,
    *,
    entry_failed: Strata | None = None,
    smc_failed: Strata | None = None,
    reference: bool = False,
    selected_on_test: bool = False,
    confidence: float = DEFAULT_CONFIDENCE,
    n_resamples: int = DEFAULT_N_RESAMPLES,
    seed: int = DEFAULT_SEED,
    alpha: float = ALPHA,
    min_effect: float = MIN_EFFECT,
) -> Comparison:
    """One entry against the SMC on shared seeds, a :class:`Comparison` (a family of one
    test; :func:`apply_holm` makes a table's verdicts).

    Stratum ``k`` of the SMC's costs holds the SMC's costs on the seeds of the entry's stratum
    ``k`` (same length); ``entry_failed`` / ``smc_failed`` are failure flags in the same shape
    (optional; without them the failure counts are ``None`` and the failure rule is not
    applied). ``reference=True`` marks the reference's own row: score 1, no test.
    ``selected_on_test=True`` marks a learned entry whose checkpoints were chosen on episodes
    that differ from the test's by sensor noise only (a training scenario that samples no
    parameter, scored on itself): its score is shown, with no test and no verdict.

    Intervals (``score_ci``, ``p_improve_ci``, ``tail_ratio_ci``) are ``[low, high]``, or
    ``None`` where nothing is tested (n = 1, selected on the test episode); ``p_value`` is
    ``None`` if untested.
    """
    _check_confidence(confidence)
    _check_n_resamples(n_resamples)
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    if not (math.isfinite(min_effect) and min_effect >= 0.0):
        raise ValueError(f"min_effect must be finite and >= 0, got {min_effect!r}")
    entry, smc = _paired_strata(entry_costs_by_stratum, smc_costs_by_stratum)
    n_episodes = sum(len(e) for e in entry)
    if n_episodes < MIN_EPISODES:
        raise ValueError(f"at least {MIN_EPISODES} episodes are needed, got {n_episodes}")
    flags = None
    if (entry_failed is None) != (smc_failed is None):
        raise ValueError("give both entry_failed and smc_failed, or neither")
    if entry_failed is not None:
        flags = (_flag_strata(entry_failed, entry, "entry_failed"),
                 _flag_strata(smc_failed, smc, "smc_failed"))

    deterministic = is_deterministic(entry, smc)
    n_strata = len(entry)
    key = test_key(entry, smc, flags, confidence=confidence, n_resamples=n_resamples,
                   seed=seed, min_effect=min_effect)
    # the episodes the counts run over: all of them, or the one distinct episode per stratum
    pick = (lambda x: x[:1]) if deterministic else (lambda x: x)
    e_all = np.concatenate([pick(e) for e in entry])
    s_all = np.concatenate([pick(s) for s in smc])
    value_d = float(np.mean([np.mean(np.log(s) - np.log(e)) for e, s in zip(entry, smc)]))
    value_w = float(np.mean([np.mean((e < s) + 0.5 * (e == s)) for e, s in zip(entry, smc)]))
    tail_e, tail_s = cvar(e_all), cvar(s_all)
    margin = math.log1p(min_effect)
    out = Comparison(
        n_strata=n_strata,
        n_episodes=n_episodes,
        episodes_per_stratum=[len(e) for e in entry],
        deterministic=deterministic,
        distinct_episodes=n_strata if deterministic else n_episodes,
        score_geomean=math.exp(value_d),
        log_ratio_mean=value_d,
        p_improve=value_w,
        wins=int(np.count_nonzero(e_all < s_all)),
        ties=int(np.count_nonzero(e_all == s_all)),
        wrecks=int(np.count_nonzero(e_all > WRECK_FACTOR * s_all)),
        mean_ratio=float(np.mean([s.mean() for s in smc]) / np.mean([e.mean() for e in entry])),
        cost_worst_decile=tail_e,
        cost_worst_decile_reference=tail_s,
        tail_ratio=tail_s / tail_e,
        p_floor=2.0 / (int(n_resamples) + 1),
        method_claim=n_strata >= MIN_TRAINING_SEEDS,
        reference=bool(reference),
        selected_on_test=bool(selected_on_test),
        confidence=float(confidence),
        n_resamples=int(n_resamples),
        seed=int(seed),
        alpha=float(alpha),
        min_effect=float(min_effect),
        test_key=key,
    )
    if flags is not None:
        fe = np.concatenate([pick(f) for f in flags[0]])
        fs = np.concatenate([pick(f) for f in flags[1]])
        # a failure costs more the earlier it comes (smc_gym.metrics.failure_cost): failing
        # before the reference on the same seed is failing where the reference had not
        earlier = fe & fs & (e_all > s_all)
        later = fe & fs & (e_all < s_all)
        out = dataclasses.replace(
            out, failures=int(fe.sum()), failures_reference=int(fs.sum()),
            failures_entry_only=int(np.count_nonzero((fe & ~fs) | earlier)),
            failures_reference_only=int(np.count_nonzero((fs & ~fe) | later)))
    if reference:
        out = dataclasses.replace(
            out, score_geomean=1.0, log_ratio_mean=0.0, score_ci=[1.0, 1.0], p_improve=0.5,
            p_improve_ci=[0.5, 0.5], mean_ratio=1.0, tail_ratio=1.0, tail_ratio_ci=[1.0, 1.0],
            wrecks=0)
    elif not deterministic and not selected_on_test:
        crossed = _one_size(entry)
        boot = paired_bootstrap(entry, smc, confidence=confidence, n_resamples=n_resamples,
                                seed=seed, crossed=crossed, margin=margin)
        tail = np.quantile(tail_bootstrap(entry, smc, n_resamples=n_resamples, seed=seed,
                                          crossed=crossed),
                           [(1.0 - confidence) / 2.0, (1.0 + confidence) / 2.0])
        out = dataclasses.replace(
            out, score_ci=[math.exp(boot.log_ratio.low), math.exp(boot.log_ratio.high)],
            p_improve_ci=[boot.p_improve.low, boot.p_improve.high],
            tail_ratio_ci=[math.exp(float(tail[0])), math.exp(float(tail[1]))],
            p_value=boot.p_value, p_holm=boot.p_value, comparisons=1, method=boot.method,
            interval_covers=(EVALUATION_NOISE_ONLY if n_strata == 1 else
                             "training seeds and evaluation episodes"))
        if n_strata >= 2:
            out = dataclasses.replace(out, **seed_level(
                [np.log(s) - np.log(e) for e, s in zip(entry, smc)], confidence=confidence,
                margin=margin))
    out.verdict, out.verdict_reason = decide(out)
    return out


def decide(result: Comparison, p_adjusted: float | None = None) -> tuple[str, str]:
    """The verdict of one comparison and why (rules in the module docstring);
    ``p_adjusted`` defaults to the result's ``p_holm``."""
    if result.reference:
        return "reference", "the reference itself"
    only = result.failures_entry_only
    if only:
        return "worse", (f"fails on {only} episode{'s' if only > 1 else ''} where the reference "
                         f"does not (or earlier)")
    if result.deterministic:
        return "n = 1", "one distinct episode per training seed: not tested"
    if result.selected_on_test:
        return SELECTED_ON_TEST, ("trained on this scenario, which samples no parameter: its "
                                  "validation episodes were the test episode up to sensor "
                                  "noise; not tested")
    p = result.p_holm if p_adjusted is None else p_adjusted
    alpha, min_effect = result.alpha, result.min_effect
    m = result.comparisons
    where = f"Holm-adjusted over {m}" if m > 1 else "one comparison"
    if p >= alpha:
        return "no difference", (f"p = {p:.2g} >= {alpha:g} ({where}) against a {min_effect:.0%} "
                                 f"margin")
    if result.n_strata >= 2 and result.seed_p is not None and result.seed_p >= alpha:
        return "no difference", (f"p = {p:.2g} ({where}), but the {result.n_strata} training "
                                 f"seeds' t-test gives p = {result.seed_p:.2g} >= {alpha:g}")
    if result.log_ratio_mean < 0:
        return "worse", f"p = {p:.2g} < {alpha:g} ({where}) against a {min_effect:.0%} margin"
    low, high = result.tail_ratio_ci
    if low >= 1.0 / (1.0 + result.tail_margin):
        return "better", f"p = {p:.2g} < {alpha:g} ({where}); tail not worse"
    why = (f"p = {p:.2g} < {alpha:g} ({where}), but the tail ratio is "
           f"{result.tail_ratio:.3g} [{low:.3g}, {high:.3g}]")
    if result.tail_ratio < 1.0:
        return BETTER_WORSE_TAIL, why
    return BETTER_UNSURE_TAIL, why


def apply_holm(results: Sequence[Comparison], alpha: float = ALPHA) -> dict[str, Any]:
    """Make ``results`` (one table's comparisons) one Holm family, in place: sets ``p_holm``,
    ``comparisons``, ``alpha``, ``verdict`` and ``verdict_reason`` of each; the reference and
    untested (``p_value`` None) results are left out of the family. Returns the family's
    summary: ``comparisons``, ``alpha``, ``correction``, ``min_effect``, ``p_floor`` and the
    verdict counts."""
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    tested = [r for r in results if r.tested]
    # one hypothesis per distinct test (module docstring): copies of a test share its p
    tests: dict[Any, list[Comparison]] = {}
    for i, r in enumerate(tested):
        tests.setdefault((r.test_key, r.p_value) if r.test_key else i, []).append(r)
    adjusted = holm([rows[0].p_value for rows in tests.values()])
    for rows, p in zip(tests.values(), adjusted, strict=True):
        for r in rows:
            r.p_holm, r.comparisons = p, len(tests)
    for r in results:
        r.alpha = float(alpha)
        r.verdict, r.verdict_reason = decide(r)
    counts = {v: sum(r.verdict == v for r in results) for v in VERDICTS}
    floors = [r.p_floor for r in tested]
    return {"comparisons": len(tests), "rows_tested": len(tested), "alpha": float(alpha),
            "correction": "holm", "min_effect": (tested[0].min_effect if tested else MIN_EFFECT),
            "p_floor": max(floors) if floors else None, "verdicts": counts}


def apply_holm_report(families: dict[str, Sequence[Comparison]],
                      alpha: float = ALPHA) -> dict[str, dict[str, Any]]:
    """Every verdict a report prints as one Holm family (its tables, sweeps and head-to-head
    tables together), in place; returns each named table's summary: :func:`apply_holm`'s for
    the whole family (``comparisons`` is the report's family size), with
    ``table_comparisons`` the table's own tested cells and ``verdicts`` its own counts."""
    whole = apply_holm([r for rows in families.values() for r in rows], alpha)
    out = {}
    for name, rows in families.items():
        out[name] = {**whole, "family": "report",
                     "table_comparisons": sum(r.tested for r in rows),
                     "verdicts": {v: sum(r.verdict == v for r in rows) for v in VERDICTS}}
    return out


def _one_size(strata: Sequence[np.ndarray]) -> bool:
    """Strata of one size: the benchmark's crossed design (every training seed on the same
    evaluation seeds)."""
    return len({len(x) for x in strata}) == 1


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")


def _check_n_resamples(n_resamples: int) -> None:
    if isinstance(n_resamples, bool) or not isinstance(n_resamples, int | np.integer) \
            or n_resamples < 1:
        raise ValueError(f"n_resamples must be an int >= 1, got {n_resamples!r}")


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
    """Costs per stratum, each raised to ``COST_FLOOR`` (a cost of 0 is reachable)."""
    strata = _as_strata(data, what)
    for k, stratum in enumerate(strata):
        bad = ~(np.isfinite(stratum) & (stratum >= 0))
        if bad.any():
            episode = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{what} must be finite and >= 0, stratum {k} episode {episode} "
                             f"is {float(stratum[episode])!r}")
    return [np.maximum(stratum, COST_FLOOR) for stratum in strata]


def _paired_strata(entry_costs: Strata, smc_costs: Strata
                   ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    entry = _cost_strata(entry_costs, "entry cost")
    smc = _cost_strata(smc_costs, "SMC cost")
    if len(entry) != len(smc):
        raise ValueError(f"entry and SMC costs must have the same strata, got {len(entry)} "
                         f"entry and {len(smc)} SMC strata")
    for k, (e, s) in enumerate(zip(entry, smc, strict=True)):
        if len(e) != len(s):
            raise ValueError(f"stratum {k} has {len(e)} entry episodes but {len(s)} SMC "
                             f"episodes; paired strata must be on the same seeds")
    return entry, smc


def _pair_1d(entry_costs: ArrayLike, smc_costs: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    for data, what in ((entry_costs, "entry cost"), (smc_costs, "SMC cost")):
        if np.ndim(data) != 1:
            raise ValueError(f"{what}s must be a 1-D sample, got shape {np.shape(data)}")
    entry = _cost_strata(np.asarray(entry_costs, dtype=float), "entry cost")[0]
    smc = _cost_strata(np.asarray(smc_costs, dtype=float), "SMC cost")[0]
    if entry.shape != smc.shape:
        raise ValueError(f"entry and SMC costs must be on the same seeds, got {entry.size} "
                         f"entry and {smc.size} SMC episodes")
    return entry, smc


def _flag_strata(data: Strata, like: list[np.ndarray], what: str) -> list[np.ndarray]:
    strata = _as_strata(data, what)
    if [len(f) for f in strata] != [len(c) for c in like]:
        raise ValueError(f"{what} must have the costs' shape, got strata of "
                         f"{[len(f) for f in strata]} for {[len(c) for c in like]} episodes")
    for k, f in enumerate(strata):
        if not np.all((f == 0.0) | (f == 1.0)):
            raise ValueError(f"{what} must hold 0 or 1 (or booleans), stratum {k} holds "
                             f"{float(f[(f != 0.0) & (f != 1.0)][0])!r}")
    return [f == 1.0 for f in strata]


def describe(values: Sequence[float | None]) -> dict[str, float | int | None]:
    """mean, IQM (scipy's 25 % trimmed mean), min, max and count of the non-``None`` values."""
    from scipy.stats import trim_mean

    v = np.array([x for x in values if x is not None], dtype=np.float64)
    if v.size == 0:
        return {"n": 0, "mean": None, "iqm": None, "min": None, "max": None}
    return {"n": int(v.size), "mean": float(v.mean()), "iqm": float(trim_mean(v, 0.25)),
            "min": float(v.min()), "max": float(v.max())}


def summarize(metrics: Sequence[dict[str, Any]],
              reference: Sequence[dict[str, Any]] | None = None, *,
              selected_on_test: bool = False) -> dict[str, Any]:
    """Per-metric :func:`describe` of per-episode metrics, the failure count and, against a
    ``reference`` on the same seeds (the SMC), the number of episodes with a lower cost and
    ``score``: the benchmark's paired comparison (:func:`smc_gym.agents.core.stats.compare`:
    geometric mean
    of cost_SMC / cost with its interval, share of seeds won, failures, tail, verdict as one
    test), with at least ``smc_gym.agents.core.stats.MIN_EPISODES`` episodes.
    ``selected_on_test`` is :func:`compare`'s: the score with no test and no verdict."""
    keys = [k for k in metrics[0] if k not in ("seed", "failed")]
    out: dict[str, Any] = {"episodes": len(metrics),
                           "failures": int(sum(m["failed"] for m in metrics)),
                           "metrics": {k: describe([m[k] for m in metrics]) for k in keys}}
    if reference is not None:
        if [m["seed"] for m in reference] != [m["seed"] for m in metrics]:
            raise ValueError("reference metrics must be on the same seeds, in the same order")
        cost = np.array([m["cost"] for m in metrics])
        ref = np.array([m["cost"] for m in reference])
        out["reference_cost"] = describe(list(ref))
        out["better_than_reference"] = int(np.sum(cost < ref))
        if len(metrics) >= MIN_EPISODES:
            out["score"] = compare(cost, ref,
                                   entry_failed=[bool(m["failed"]) for m in metrics],
                                   smc_failed=[bool(m["failed"]) for m in reference],
                                   selected_on_test=selected_on_test
                                   ).as_dict()  # a summary is a JSON record (eval.json)
    return out
