"""Batched simulator of the bilateral task: :class:`smc_gym.kernel.BatchSim` with its kernels."""

from __future__ import annotations

from smc_gym.bilateral import physics as ph
from smc_gym.kernel import BatchSim


class BilateralSim(BatchSim):
    """State of ``num_envs`` bilateral-task environments sharing ``control_dt``/``sim_dt``."""

    physics = ph
    reset_kernel = staticmethod(ph.bilateral_reset)
    step_kernel = staticmethod(ph.bilateral_step)
