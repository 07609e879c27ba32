# The budget axis (configs/benchmark/budget_bilateral.yaml): the residual hybrid (the SMC
# plus a learned correction of bounded authority), its settings and trial length searched.
name: budget_bilateral_residual
task: bilateral
scenario: randomized
train: ../../train/bilateral_residual_ppo.yaml
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  residual.authority: {low: 0.05, high: 0.5, log: true}
  train.total_timesteps: {choices: [250000, 500000, 1000000, 2000000, 4000000]}
budget: {cpu_seconds: 6000}
validation: {episodes: 32}
seed: 0
