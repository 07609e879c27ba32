"""The evaluation-seed policy."""

import pytest

from agents.seeds import EVAL_SEEDS, check_training_seed, eval_seeds
from smc_gym.config import ConfigError


def test_seed_policy_keeps_evaluation_seeds_out_of_training():
    assert check_training_seed(0) == 0 and check_training_seed(999_999) == 999_999
    with pytest.raises(ConfigError, match="reserved for evaluation"):
        check_training_seed(EVAL_SEEDS[0])
    assert eval_seeds(10) == EVAL_SEEDS[:10] and len(set(EVAL_SEEDS)) == len(EVAL_SEEDS)
    with pytest.raises(ConfigError):
        eval_seeds(0)
