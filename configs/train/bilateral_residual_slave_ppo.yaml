# Residual PPO on the slave side only, plain SMC master, training distribution (randomized);
# the residual settings are those of contact_residual_ppo.yaml.
# Measured results: docs/training.md#measured-results.
name: bilateral_residual_slave_ppo
task: bilateral
scenario: randomized
algo:
  name: ppo
  learning_rate: 1.0e-4
  policy_kwargs: {log_std_init: -2.0}
train: {total_timesteps: 2000000}
residual: {enabled: true, side: slave}
eval: {final_scenarios: [sponge, steel, heldout]}
