# The budget axis on the piezo task (configs/benchmark/budget_piezo.yaml): TD3's settings and its
# trial length (the space of configs/tune/piezo_td3.yaml). The benchmark sets the budget (its
# largest, in CPU-seconds) and reads the smaller ones off this study's first trials.
name: budget_piezo_td3
task: piezo
scenario: randomized
train: ../../train/piezo_td3.yaml
set: ["train.checkpoint_freq=0"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 3.0e-3, log: true}
  algo.action_noise_std: {low: 0.03, high: 0.5, log: true}
  algo.gamma: {choices: [0.98, 0.99, 0.995]}
  train.num_envs: {choices: [16, 32, 64]}
  train.total_timesteps: {choices: [50000, 100000, 300000]}
budget: {cpu_seconds: 1800}
validation: {episodes: 32}
seed: 0
