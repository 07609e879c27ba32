"""The paper's claims (Figs. 3 and 7, Secs. 2.3 and 2.4) as pass/fail checks of a controller.
Imports ``smc_gym.agents.core`` and below."""
