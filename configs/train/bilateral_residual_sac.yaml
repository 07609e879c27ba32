# Residual SAC on the tuned bilateral SMC, both sides, training distribution (randomized).
# Measured results: docs/training.md#measured-results.
name: bilateral_residual_sac
task: bilateral
scenario: randomized
algo:
  name: sac
  ent_coef: auto_0.01
  policy_kwargs: {log_std_init: -3.0}
train: {total_timesteps: 500000}
residual: {enabled: true}
eval: {final_scenarios: [sponge, steel, heldout]}
