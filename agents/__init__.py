"""Learning, evaluation, the benchmark, the paper's claims and the ``smc-gym`` CLI.

Installed as ``smc_gym.agents``. Rooms, imports pointing down only (``tests/test_layout.py``):
``cli`` -> ``benchmark`` -> (``learning``, ``claims``) -> ``core`` -> ``smc_gym.baselines``
-> ``smc_gym``.
"""
