# Pure TD3 on bilateral `sponge`, 600 CPU-s (the budget of the bilateral studies). The shipped
# 1M-step run did not learn (the slave never reached the wall), nor did noise 0.3 in a probe;
# trials train 300k steps, pruned at 100k and 200k.
# Run: docs/training.md#pure-sac-and-td3-tuned.
name: bilateral_td3
task: bilateral
scenario: sponge
train: configs/train/bilateral_td3.yaml
set: ["train.total_timesteps=300000", "train.checkpoint_freq=0", "normalize.reward_floor=true"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 3.0e-3, log: true}
  algo.action_noise_std: {low: 0.03, high: 0.5, log: true}
  algo.gamma: {choices: [0.98, 0.99, 0.995]}
  train.num_envs: {choices: [16, 32, 64]}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
