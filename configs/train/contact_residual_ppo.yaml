# Residual PPO on the tuned SMC, contact task, training distribution (randomized).
# A slow, quiet residual (learning_rate, log_std_init) on the defaults' authority 0.2 and
# integrate: own: the untrained hybrid is the SMC, and training keeps it close
# (docs/training.md#what-mattered). Measured results: docs/training.md#measured-results.
name: contact_residual_ppo
task: contact
scenario: randomized
algo:
  name: ppo
  learning_rate: 1.0e-4
  policy_kwargs: {log_std_init: -2.0}
train: {total_timesteps: 2000000}
residual: {enabled: true}
