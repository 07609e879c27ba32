# Pure PPO on the piezo task's training distribution (randomized): the policy drives the
# amplifier directly, with no SMC inside. The budget of the hybrids (piezo_residual_ppo,
# piezo_scheduled_ppo), so the three compare at equal cost. Measured results: docs/piezo.md.
name: piezo_ppo
task: piezo
scenario: randomized
algo: {name: ppo}
train: {total_timesteps: 500000}
