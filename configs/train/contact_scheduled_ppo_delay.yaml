# Gain-scheduled SMC under measurement delay: the policy sets the SMC's five gains (within
# [1/4, 4] of the preset) at every step; untrained, it is the shipped SMC. The budget and
# validation of contact_residual_ppo_delay, so the two hybrids compare at equal cost.
name: contact_scheduled_ppo_delay
task: contact
scenario: randomized-delay
algo:
  name: ppo
  learning_rate: 1.0e-4
train: {total_timesteps: 2000000}
schedule: {enabled: true}
