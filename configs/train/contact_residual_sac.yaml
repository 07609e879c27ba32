# Residual SAC on the tuned SMC, contact task, training distribution (randomized).
# Measured results: docs/training.md#measured-results.
name: contact_residual_sac
task: contact
scenario: randomized
algo:
  name: sac
  ent_coef: auto_0.01
  policy_kwargs: {log_std_init: -3.0}
train: {total_timesteps: 500000}
residual: {enabled: true}
