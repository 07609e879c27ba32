# Pure PPO on the contact task, paper plant at the RL rate (nominal, no force limit).
# Measured results: docs/training.md#measured-results.
name: contact_ppo
task: contact
scenario: nominal
algo: {name: ppo}
train: {total_timesteps: 6000000}  # half of it tracked worse (docs/training.md)
