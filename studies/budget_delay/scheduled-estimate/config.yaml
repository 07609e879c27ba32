env: {}
set: []
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints: []
name: budget_contact_delay_estimate
task: contact
scenario: randomized-delay
train: {checkout}/configs/tune/budget/../../train/contact_scheduled_ppo_delay_estimate.yaml
space:
  algo.learning_rate:
    low: 3.0e-05
    high: 0.001
    log: true
  algo.policy_kwargs.log_std_init:
    low: -3.0
    high: 0.0
  schedule.bound:
    low: 1.5
    high: 8.0
    log: true
  train.total_timesteps:
    choices:
    - 250000
    - 500000
    - 1000000
    - 2000000
    - 4000000
budget:
  cpu_seconds: 6000.0
