# Pure TD3 on the bilateral task, sponge environment.
# Measured results: docs/training.md#measured-results.
name: bilateral_td3
task: bilateral
scenario: sponge
algo: {name: td3}
train: {total_timesteps: 1000000}
eval: {final_scenarios: [steel, heldout]}
