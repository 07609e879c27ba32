# Pure TD3 on the contact task, nominal scenario.
# Measured results: docs/training.md#measured-results.
name: contact_td3
task: contact
scenario: nominal
algo: {name: td3}
train: {total_timesteps: 1000000}
