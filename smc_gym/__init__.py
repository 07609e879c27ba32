"""smc-gym: motion-control benchmark environments from the SMC framework of Šabanović.

Importing the package registers the Gymnasium environments:

* ``smc_gym/Contact1D-v0``: 1-DOF mass in contact with a moving obstacle (paper Sec. 3.2).
* ``smc_gym/Bilateral1D-v0``: master/slave bilateral control with an operator and a wall
  (paper Sec. 3.4).
* ``smc_gym/Piezo1D-v0``: a hysteretic PZT stack pressing a load cell (paper Sec. 3.2, Figs.
  4-5).

``gym.make_vec(env_id, num_envs=N)`` returns the native vector env of a task (all sub-envs in one
call of the compiled physics); ``vectorization_mode="sync"`` gives Gymnasium's ``SyncVectorEnv``.
"""

from __future__ import annotations

__version__ = "0.1.0"

# Every task, its env ids and entry points come from one table, smc_gym.tasks.TASK_SPECS: a new
# task is one package and one entry there. Entry points are names, so an env's module (and the
# hybrids' SB3 and torch) is imported only when the env is made.
from smc_gym.tasks import TASK_SPECS, register_envs  # noqa: E402

TASKS = tuple(TASK_SPECS)
register_envs()
