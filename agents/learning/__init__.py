"""Learning: train configs, the training loop (Stable-Baselines3), run folders as controllers,
the residual hybrids and two-agent teams. Imports ``smc_gym.agents.core`` and below."""
