"""Batched simulator of the contact task: the state and buffers that the kernel works on.

:class:`ContactSim` is shared by the single Gymnasium env (``num_envs == 1``) and the native
vector env. It owns no randomness: parameters and noise keys are handed to :meth:`reset` by the
env, which draws them from its ``np_random``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from smc_gym.contact import physics as ph
from smc_gym.contact.params import ContactParams
from smc_gym.params_base import check_batch_member


class ContactSim:
    """State of ``num_envs`` contact-task environments that share ``control_dt``/``sim_dt``."""

    def __init__(self, num_envs: int, control_dt: float, n_substeps: int, max_delay: int) -> None:
        self.num_envs = num_envs
        self.control_dt = float(control_dt)
        self.n_substeps = int(n_substeps)
        self.P = np.zeros((num_envs, ph.N_PARAMS))
        self.state = np.zeros((num_envs, ph.N_STATE))
        self.k = np.zeros(num_envs, dtype=np.int64)
        self.key = np.zeros(num_envs, dtype=np.uint64)
        self.buf = np.zeros((num_envs, int(max_delay) + 1, 3))
        self.prev_action = np.zeros(num_envs)
        self.sig = np.zeros((num_envs, ph.N_SIGNALS))
        self.obs = np.zeros((num_envs, ph.OBS_DIM), dtype=np.float32)
        self.reward = np.zeros(num_envs)
        self.failure = np.zeros(num_envs, dtype=np.int64)
        self.max_delay = int(max_delay)

    def reset(self, idx: np.ndarray, params: Sequence[ContactParams], keys: np.ndarray) -> None:
        """Start new episodes in envs ``idx`` with the given parameters and noise keys."""
        idx = np.asarray(idx, dtype=np.int64)
        for j, i in enumerate(idx):
            p = params[j]
            check_batch_member(p, self.control_dt, self.n_substeps, self.max_delay)
            self.P[i] = ph.pack_params(p)
            self.state[i, ph.X], self.state[i, ph.V] = p.x0, p.v0
        self.key[idx] = keys
        self.failure[idx] = 0
        self.reward[idx] = 0.0
        ph.contact_reset(self.P, idx, self.state, self.k, self.key, self.buf, self.prev_action,
                         self.sig, self.obs)

    def step(self, action: np.ndarray) -> None:
        """Advance all envs by one control interval; ``action`` (num_envs,) in [-1, 1]."""
        ph.contact_step(self.P, action, self.state, self.k, self.key, self.buf, self.prev_action,
                        self.control_dt, self.n_substeps, self.sig, self.obs, self.reward,
                        self.failure)
