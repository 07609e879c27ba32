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

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

TASKS = ("contact", "bilateral", "piezo")

if "smc_gym/Contact1D-v0" not in registry:
    register(id="smc_gym/Contact1D-v0", entry_point="smc_gym.contact.env:Contact1DEnv",
             vector_entry_point="smc_gym.contact.vector_env:Contact1DVectorEnv")

if "smc_gym/Bilateral1D-v0" not in registry:
    register(id="smc_gym/Bilateral1D-v0", entry_point="smc_gym.bilateral.env:Bilateral1DEnv",
             vector_entry_point="smc_gym.bilateral.vector_env:Bilateral1DVectorEnv")

if "smc_gym/Piezo1D-v0" not in registry:
    register(id="smc_gym/Piezo1D-v0", entry_point="smc_gym.piezo.env:Piezo1DEnv",
             vector_entry_point="smc_gym.piezo.vector_env:Piezo1DVectorEnv")

# The hybrids (smc_gym.agents.learning.residual and .scheduled): the SMC plus a learned
# correction, or the SMC with learned gains, for users who train with plain SB3 or rl_zoo3.
# Registration is by name, so importing smc_gym still imports neither the baselines nor torch;
# the hybrid's class takes the task as a keyword, so a new task needs no code in agents.
for _task, _name in (("contact", "Contact1D"), ("bilateral", "Bilateral1D"),
                     ("piezo", "Piezo1D")):
    for _kind, _module in (("Residual", "residual"), ("Scheduled", "scheduled")):
        if f"smc_gym/{_name}{_kind}-v0" not in registry:
            _where = f"smc_gym.agents.learning.{_module}:{_kind}"
            register(id=f"smc_gym/{_name}{_kind}-v0", entry_point=f"{_where}Env",
                     vector_entry_point=f"{_where}VectorEnv", kwargs={"task": _task})
