# Pure SAC on bilateral `sponge`, 600 CPU-s (the budget of the bilateral studies,
# bilateral_smc.yaml and bilateral_scheduled.yaml). The shipped 1M-step run cost 744 CPU-s and
# learned partly (cost 68 against PPO's 6.1), so trials train 300k steps, pruned at 100k and 200k.
# Run: docs/training.md#pure-sac-and-td3-tuned.
name: bilateral_sac
task: bilateral
scenario: sponge
train: configs/train/bilateral_sac.yaml
set: ["train.total_timesteps=300000", "train.checkpoint_freq=0", "normalize.reward_floor=true"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}
  algo.ent_coef: {choices: [auto, auto_0.1, auto_0.01]}
  algo.gamma: {choices: [0.98, 0.99, 0.995]}
  train.num_envs: {choices: [16, 32, 64]}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
