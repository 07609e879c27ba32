import numpy as np
import pytest

import smc_gym  # noqa: F401  (registers the envs)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
