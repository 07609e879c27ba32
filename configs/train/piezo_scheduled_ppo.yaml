# Gain-scheduled piezo SMC on the training distribution (randomized): the policy sets the SMC's
# five gains (within [1/4, 4] of the reference preset) at every step; untrained, it is the
# shipped `smc`. The budget of piezo_ppo and piezo_residual_ppo.
name: piezo_scheduled_ppo
task: piezo
scenario: randomized
algo:
  name: ppo
  learning_rate: 1.0e-4
train: {total_timesteps: 500000}
schedule: {enabled: true}
