# Residual PPO trained where the SMC is weakest: the training distribution plus 0-2 steps of
# measurement delay (heldout has the same delays). Scored against the SMC and against the SMC
# re-tuned on the same distribution (smc-delay). The residual settings are those of
# contact_residual_ppo.yaml. Measured results: docs/training.md#measured-results.
name: contact_residual_ppo_delay
task: contact
scenario: randomized-delay
algo:
  name: ppo
  learning_rate: 1.0e-4
  policy_kwargs: {log_std_init: -2.0}
train: {total_timesteps: 2000000}
residual: {enabled: true}
