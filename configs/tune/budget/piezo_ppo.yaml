# The budget axis on the piezo task (configs/benchmark/budget_piezo.yaml): pure PPO's settings and
# its trial length. The benchmark sets the budget (its largest, in CPU-seconds) and reads the
# smaller ones off this study's first trials.
name: budget_piezo_ppo
task: piezo
scenario: randomized
train: ../../train/piezo_ppo.yaml
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  train.total_timesteps: {choices: [500000, 1000000, 2000000, 4000000, 8000000]}
budget: {cpu_seconds: 1800}
validation: {episodes: 32}
seed: 0
