# The budget axis (configs/benchmark/budget_bilateral.yaml): pure PPO (no SMC inside) on the
# bilateral training distribution, its settings and trial length searched.
name: budget_bilateral_ppo
task: bilateral
scenario: randomized
train: ../../train/bilateral_ppo.yaml
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  train.total_timesteps: {choices: [1000000, 2000000, 4000000, 8000000]}
budget: {cpu_seconds: 6000}
validation: {episodes: 32}
seed: 0
