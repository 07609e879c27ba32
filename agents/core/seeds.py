"""Every seed a run or a tool uses, from disjoint ranges by construction.

Four ranges, half-open, for every accepted input (``docs/training.md``, "Seeds"):

| range | seeds | derived by | inputs |
|---|---|---|---|
| tuning | [980 000, 981 000) | ``tuning_seeds(n)[j] = 980 000 + j`` | n in 1..1000 |
| validation | [990 000, 991 000) | ``validation_seeds(n)[j] = 990 000 + j`` | n in 1..1000 |
| evaluation | [1 000 000, 1 001 000) | ``eval_seeds(n)[j] = 1 000 000 + j`` | n in 1..1000 |
| training env | [2 000 000, 6 096 000) | ``2 000 000 + 4096 s + i`` | s <= 999, i <= 4095 |

* Training env ``i`` of a run with training seed ``s`` starts from episode seed ``2 000 000 +
  4096 s + i``: every training seed has a block of its own (``ENV_SEED_STRIDE`` = the largest
  ``num_envs``), so two training seeds never share an episode stream and a method's training
  seeds are independent samples. (stable-baselines3's constructor seeds env ``i`` with ``model
  seed + i``, which made seeds 1, 2 and 3 share 30 of their 32 env streams;
  ``smc_gym.agents.learning.train``
  re-seeds the envs after building the model.) :func:`algorithm_seed` (``s``) seeds Python,
  NumPy, torch and the action space; those generators never make an episode.
* Tuning seeds served the first searches behind the shipped SMC presets (docs/tuning.md) and
  stay reserved for searches that must not share episodes with model selection. ``smc-gym
  tune`` scores both sides of a comparison on the validation seeds, the episodes a learner's
  model selection uses, so a tuned SMC and a tuned learner are chosen on the same episodes.
* Validation seeds serve model selection during training (``smc_gym.agents.learning.train``).
* Training seeds themselves are split in two: ``0..MAX_BENCHMARK_TRAIN_SEED`` (899) for the runs
  a benchmark scores, and ``TUNING_TRAIN_SEED`` (900, in ``900..999``) for every trial of
  ``smc-gym tune``, so the config a search selects is never selected on a training seed the
  benchmark then scores it with (the trial with the best seed-1 run would otherwise be favoured
  on the benchmark's seed 1).
* Evaluation seeds are shared by every controller; nothing trains, tunes or selects on them.

The limits (``MAX_TRAIN_SEED``, ``MAX_NUM_ENVS``, ``MAX_*_EPISODES``) are the ones the run
config's schema accepts (``smc_gym.agents.learning.config`` imports them). :func:`check_partition`
computes
the image of every derivation over its whole accepted input box by interval arithmetic (the
derivations are written once and evaluated on :class:`Span` as on ints) and raises if two images
overlap; it runs at import, so a limit raised past the next range stops everything at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from smc_gym.config import ConfigError

#: largest accepted training seed (``train.seed``, ``--seed``)
MAX_TRAIN_SEED = 999
#: largest training seed a benchmark entry may score (its ``seeds``); the seeds above it are
#: the tuning trials'
MAX_BENCHMARK_TRAIN_SEED = 899
#: the training seed of every tuning trial (``smc-gym tune``)
TUNING_TRAIN_SEED = 900
#: largest accepted number of training envs (``train.num_envs``)
MAX_NUM_ENVS = 4096
#: largest accepted number of tuning episodes (per candidate)
MAX_TUNING_EPISODES = 1000
#: largest accepted ``eval.validation_episodes``
MAX_VALIDATION_EPISODES = 1000
#: largest accepted number of evaluation episodes (``eval.final_episodes``, ``--episodes``)
MAX_EVAL_EPISODES = 1000

TUNING_SEED_BASE = 980_000
TRAIN_ENV_SEED_BASE = 2_000_000
#: training seed s owns the env seeds TRAIN_ENV_SEED_BASE + ENV_SEED_STRIDE s + [0, stride)
ENV_SEED_STRIDE = MAX_NUM_ENVS
VALIDATION_SEED_BASE = 990_000
EVAL_SEED_BASE = 1_000_000


@dataclass(frozen=True)
class Span:
    """The integers ``lo..hi`` (both included): what a derivation can return over a box."""

    lo: int
    hi: int

    def __post_init__(self) -> None:
        if self.lo > self.hi:
            raise ValueError(f"empty span {self.lo}..{self.hi}")

    def __add__(self, other: Span | int) -> Span:
        if isinstance(other, Span):
            return Span(self.lo + other.lo, self.hi + other.hi)
        return Span(self.lo + other, self.hi + other)

    __radd__ = __add__

    def __mul__(self, k: int) -> Span:
        return Span(min(self.lo * k, self.hi * k), max(self.lo * k, self.hi * k))

    __rmul__ = __mul__

    def as_range(self) -> range:
        return range(self.lo, self.hi + 1)


# The derivations, on ints and on Spans alike (check_partition evaluates them on Spans).

def _train_env(train_seed: Any, index: Any) -> Any:
    return TRAIN_ENV_SEED_BASE + ENV_SEED_STRIDE * train_seed + index


def _tuning(j: Any) -> Any:
    return TUNING_SEED_BASE + j


def _validation(j: Any) -> Any:
    return VALIDATION_SEED_BASE + j


def _evaluation(j: Any) -> Any:
    return EVAL_SEED_BASE + j


def _fmt(r: range) -> str:
    return f"[{r.start:_}, {r.stop:_})".replace("_", " ")


def seed_ranges(max_train_seed: int = MAX_TRAIN_SEED, max_num_envs: int = MAX_NUM_ENVS,
                max_tuning: int = MAX_TUNING_EPISODES,
                max_validation: int = MAX_VALIDATION_EPISODES,
                max_eval: int = MAX_EVAL_EPISODES) -> dict[str, range]:
    """The image of each derivation over its whole accepted input box, as a half-open range."""
    return {
        "training env": _train_env(Span(0, max_train_seed), Span(0, max_num_envs - 1)).as_range(),
        "tuning": _tuning(Span(0, max_tuning - 1)).as_range(),
        "validation": _validation(Span(0, max_validation - 1)).as_range(),
        "evaluation": _evaluation(Span(0, max_eval - 1)).as_range(),
    }


def check_partition(**limits: int) -> dict[str, range]:
    """:func:`seed_ranges` for ``limits`` (the module's by default), after checking that the
    ranges are non-negative and pairwise disjoint; ``ValueError`` names the two that overlap."""
    if limits.get("max_num_envs", MAX_NUM_ENVS) > ENV_SEED_STRIDE:
        raise ValueError(f"training env seeds: num_envs up to {limits['max_num_envs']} would "
                         f"cross into the next training seed's block of {ENV_SEED_STRIDE}")
    ranges = seed_ranges(**limits)
    ordered = sorted(ranges.items(), key=lambda kv: kv[1].start)
    if ordered[0][1].start < 0:
        raise ValueError(f"{ordered[0][0]} seeds {_fmt(ordered[0][1])} go below 0")
    for (a, ra), (b, rb) in zip(ordered, ordered[1:]):
        if ra.stop > rb.start:
            raise ValueError(f"{a} seeds {_fmt(ra)} overlap {b} seeds {_fmt(rb)}")
    return ranges


#: The partition for the accepted limits, checked at import.
SEED_RANGES: dict[str, range] = check_partition()
TRAIN_ENV_SEEDS = SEED_RANGES["training env"]
TUNING_SEEDS = SEED_RANGES["tuning"]
VALIDATION_SEEDS = SEED_RANGES["validation"]
#: Evaluation seeds shared by every method and scenario (take the first n).
EVAL_SEEDS: tuple[int, ...] = tuple(SEED_RANGES["evaluation"])


def _is_int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _count(n: int, maximum: int, what: str) -> int:
    if not _is_int(n) or not 1 <= n <= maximum:
        raise ConfigError(f"number of {what} episodes must be in 1..{maximum}, got {n!r}")
    return n


def check_training_seed(seed: int) -> int:
    """``seed`` if it is an accepted training seed (0..MAX_TRAIN_SEED), else ``ConfigError``."""
    if not _is_int(seed) or not 0 <= seed <= MAX_TRAIN_SEED:
        raise ConfigError(f"training seed must be an integer in 0..{MAX_TRAIN_SEED} (its env "
                          f"seeds stay below the tuning, validation and evaluation seeds), "
                          f"got {seed!r}")
    return seed


def algorithm_seed(train_seed: int) -> int:
    """Seed of Python, NumPy, torch and the action space (SB3's ``seed=``) for a run."""
    return check_training_seed(train_seed)


def train_env_seed(train_seed: int, index: int) -> int:
    """Episode seed of training env ``index`` (0..MAX_NUM_ENVS-1) of run ``train_seed``."""
    check_training_seed(train_seed)
    if not _is_int(index) or not 0 <= index < MAX_NUM_ENVS:
        raise ConfigError(f"training env index must be in 0..{MAX_NUM_ENVS - 1}, got {index!r}")
    return _train_env(train_seed, index)


def train_env_seeds(train_seed: int, num_envs: int) -> tuple[int, ...]:
    """Episode seeds of the ``num_envs`` training envs of run ``train_seed``."""
    if not _is_int(num_envs) or not 1 <= num_envs <= MAX_NUM_ENVS:
        raise ConfigError(f"num_envs must be in 1..{MAX_NUM_ENVS}, got {num_envs!r}")
    return tuple(train_env_seed(train_seed, i) for i in range(num_envs))


def tuning_seeds(n: int) -> tuple[int, ...]:
    """The first ``n`` tuning seeds (SMC gain searches, hyperparameter searches)."""
    return tuple(_tuning(j) for j in range(_count(n, MAX_TUNING_EPISODES, "tuning")))


def validation_seeds(n: int) -> tuple[int, ...]:
    """The first ``n`` validation seeds (model selection during training)."""
    return tuple(_validation(j)
                 for j in range(_count(n, MAX_VALIDATION_EPISODES, "validation")))


def eval_seeds(n: int) -> tuple[int, ...]:
    """The first ``n`` evaluation seeds, shared by every controller."""
    return EVAL_SEEDS[:_count(n, MAX_EVAL_EPISODES, "evaluation")]
