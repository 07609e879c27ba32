"""Batched simulator of the piezo task: :class:`smc_gym.kernel.BatchSim` with its kernels."""

from __future__ import annotations

from smc_gym.kernel import BatchSim
from smc_gym.piezo import physics as ph


class PiezoSim(BatchSim):
    """State of ``num_envs`` piezo-task environments that share ``control_dt``/``sim_dt``."""

    physics = ph
    reset_kernel = staticmethod(ph.piezo_reset)
    step_kernel = staticmethod(ph.piezo_step)
