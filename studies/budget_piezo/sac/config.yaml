env: {}
set:
- train.checkpoint_freq=0
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints: []
name: budget_piezo_sac
task: piezo
scenario: randomized
train: {checkout}/configs/tune/budget/../../train/piezo_sac.yaml
space:
  algo.learning_rate:
    low: 0.0001
    high: 0.001
    log: true
  algo.ent_coef:
    choices:
    - auto_0.001
    - auto_0.01
    - auto_0.1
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
