"""The paper's claims (Figs. 3, 5 and 7, Secs. 2.3 and 2.4) as pass/fail checks of a
controller, one module per claim, registered in :mod:`smc_gym.agents.claims.paper`. Imports
``smc_gym.agents.core`` and below."""
