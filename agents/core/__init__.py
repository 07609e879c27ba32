"""The core every other room of ``smc_gym.agents`` uses: the one rollout loop, seeds, the
statistics of a score against the SMC, plots and atomic file I/O. Imports only ``smc_gym`` and
``smc_gym.baselines``."""
