env: {}
set:
- train.checkpoint_freq=0
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints: []
name: budget_piezo_td3
task: piezo
scenario: randomized
train: {checkout}/configs/tune/budget/../../train/piezo_td3.yaml
space:
  algo.learning_rate:
    low: 0.0001
    high: 0.003
    log: true
  algo.action_noise_std:
    low: 0.03
    high: 0.5
    log: true
  algo.gamma:
    choices:
    - 0.98
    - 0.99
    - 0.995
  train.num_envs:
    choices:
    - 16
    - 32
    - 64
  train.total_timesteps:
    choices:
    - 50000
    - 100000
    - 300000
budget:
  cpu_seconds: 1800.0
