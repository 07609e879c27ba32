# Pure SAC on the piezo task (randomized), 600 CPU-s: the budget of the piezo SMC study
# (piezo_smc.yaml) and of the other learner studies. Trials train 300k steps, pruned at the
# validations of 100k and 200k, with the reward floor, the search of contact_sac.yaml and
# bilateral_sac.yaml. Measured: docs/training.md#pure-sac-and-td3-tuned.
name: piezo_sac
task: piezo
scenario: randomized
train: configs/train/piezo_sac.yaml
set: ["train.total_timesteps=300000", "train.checkpoint_freq=0", "normalize.reward_floor=true"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}
  algo.ent_coef: {choices: [auto_0.001, auto_0.01, auto_0.1]}
  algo.gamma: {choices: [0.98, 0.99, 0.995]}
  train.num_envs: {choices: [16, 32, 64]}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
