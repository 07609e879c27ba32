env: {}
set: []
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints: []
name: budget_piezo_ppo
task: piezo
scenario: randomized
train: {checkout}/configs/tune/budget/../../train/piezo_ppo.yaml
space:
  algo.learning_rate:
    low: 3.0e-05
    high: 0.001
    log: true
  algo.policy_kwargs.log_std_init:
    low: -3.0
    high: 0.0
  train.total_timesteps:
    choices:
    - 500000
    - 1000000
    - 2000000
    - 4000000
    - 8000000
budget:
  cpu_seconds: 1800.0
