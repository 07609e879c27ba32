# Gain-scheduled bilateral SMC on the training distribution: the policy sets the SMC's six
# gains (within [1/4, 4] of the preset) at every step; untrained, it is the shipped SMC.
name: bilateral_scheduled_ppo
task: bilateral
scenario: randomized
algo:
  name: ppo
  learning_rate: 1.0e-4
train: {total_timesteps: 500000}
schedule: {enabled: true}
eval: {final_scenarios: [sponge, steel, heldout]}
