"""Learning, evaluation, benchmark and the ``smc-gym`` CLI (imports ``smc_gym`` and ``baselines``)."""
