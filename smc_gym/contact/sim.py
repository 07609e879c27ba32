"""Batched simulator of the contact task: :class:`smc_gym.kernel.BatchSim` with its kernels."""

from __future__ import annotations

from smc_gym.contact import physics as ph
from smc_gym.kernel import BatchSim


class ContactSim(BatchSim):
    """State of ``num_envs`` contact-task environments that share ``control_dt``/``sim_dt``."""

    physics = ph
    reset_kernel = staticmethod(ph.contact_reset)
    step_kernel = staticmethod(ph.contact_step)
