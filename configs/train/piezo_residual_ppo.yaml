# Residual PPO on the piezo task's reference SMC, training distribution (randomized): the slow,
# quiet residual of contact_residual_ppo (learning_rate, log_std_init) on the defaults'
# authority 0.2 and integrate: own, so the untrained hybrid is the SMC. Measured results:
# docs/piezo.md.
name: piezo_residual_ppo
task: piezo
scenario: randomized
algo:
  name: ppo
  learning_rate: 1.0e-4
  policy_kwargs: {log_std_init: -2.0}
train: {total_timesteps: 500000}
residual: {enabled: true}
