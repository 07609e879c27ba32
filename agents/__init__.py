"""Learning, evaluation, benchmark and the ``smc-gym`` CLI (uses ``smc_gym`` and ``baselines``)."""
