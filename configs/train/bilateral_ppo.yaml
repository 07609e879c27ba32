# Pure PPO on the bilateral task, both actuators, sponge environment.
# Measured results: docs/training.md#measured-results.
name: bilateral_ppo
task: bilateral
scenario: sponge
algo: {name: ppo}
train: {total_timesteps: 6000000}  # half of it missed the force target (docs/training.md)
eval: {final_scenarios: [steel, heldout]}
